# gearsweep — build, test and run.  `make` builds build/gearsweep.
CC      ?= cc
CFLAGS  ?= -O2 -g
BUILD   ?= build

# SUNDIALS: Debian's libsundials-dev, or the prefix SUNDIALS_DIR names (include/ and lib/,
# lib64/ or lib/<multiarch>/; linked with an rpath), e.g. a cluster's module or the
# optimised build of `make sundials` in build/sundials, which is the default once it exists
# (SUNDIALS_DIR= chooses Debian's even then).  scripts/sundials_config.sh stops the build
# when the chosen one is missing, and names it in $(BUILD)/sundials_build.h.
SUNDIALS_LOCAL := build/sundials
comma := ,
ifeq ($(origin SUNDIALS_DIR),undefined)
SUNDIALS_DIR := $(if $(wildcard $(SUNDIALS_LOCAL)/gearsweep-sundials.txt),$(abspath $(SUNDIALS_LOCAL)))
endif
ifneq ($(SUNDIALS_DIR),)
SUNDIALS_PREFIX := $(abspath $(SUNDIALS_DIR))
SUNDIALS_LIBDIR := $(patsubst %/,%,$(dir $(firstword $(foreach d,lib64 lib lib/$(shell $(CC) -print-multiarch 2>/dev/null),\
                     $(wildcard $(SUNDIALS_PREFIX)/$(d)/libsundials_arkode.so $(SUNDIALS_PREFIX)/$(d)/libsundials_arkode.a)))))
SUNDIALS_INC    := $(if $(filter /usr,$(SUNDIALS_PREFIX)),,-I$(SUNDIALS_PREFIX)/include)
SUNDIALS_LDFLAGS := $(if $(SUNDIALS_LIBDIR),-L$(SUNDIALS_LIBDIR) -Wl$(comma)-rpath$(comma)$(SUNDIALS_LIBDIR))
else
SUNDIALS_LIBDIR := $(patsubst %/,%,$(dir $(realpath $(shell $(CC) -print-file-name=libsundials_arkode.so 2>/dev/null))))
endif

override CFLAGS += -std=c11 -D_GNU_SOURCE -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -fopenmp -Iinclude \
                   $(SUNDIALS_INC)
LDLIBS  = $(SUNDIALS_LDFLAGS) -lsundials_kinsol -lsundials_arkode -lsundials_cvode -lsundials_nvecserial \
          -lsundials_sunlinsoldense -lsundials_sunmatrixdense -lsundials_generic -lfftw3_threads -lfftw3 -linih \
          -llapack -lm

LIB_SRC := $(filter-out src/main.c,$(wildcard src/*.c))
LIB_OBJ := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)

all: $(BUILD)/gearsweep

TEST_SRC := $(wildcard tests/test_*.c)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)

# Each object depends on the headers it includes: -MMD -MP writes them to a .d file beside it;
# and every one on the choice of SUNDIALS (another SUNDIALS_DIR rebuilds them all).
$(BUILD)/obj/%.o: src/%.c $(BUILD)/sundials_build.h | $(BUILD)/obj
	$(CC) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/obj/sundials_info.o: override CFLAGS += -I$(BUILD)

# Made afresh at every build, rewritten only when the choice of SUNDIALS changed.
$(BUILD)/sundials_build.h: FORCE | $(BUILD)/obj
	@scripts/sundials_config.sh $@ '$(SUNDIALS_PREFIX)' '$(SUNDIALS_LIBDIR)'

# SUNDIALS 6.4.1 with optimisation from Debian's source package into build/sundials, then
# the program linked with it (scripts/build_sundials.sh).
sundials:
	scripts/build_sundials.sh $(SUNDIALS_LOCAL)
	$(MAKE) all

$(BUILD)/obj:
	mkdir -p $@

# Made afresh, so that a renamed or removed module leaves no stale member behind.
$(BUILD)/libgearsweep.a: $(LIB_OBJ)
	rm -f $@
	ar rcs $@ $^

$(BUILD)/gearsweep: $(BUILD)/obj/main.o $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) $^ $(LDLIBS) -o $@

$(BUILD)/tests/%: tests/%.c $(BUILD)/libgearsweep.a | $(BUILD)/tests
	$(CC) $(CFLAGS) -MMD -MP -Itests $< $(BUILD)/libgearsweep.a $(LDLIBS) -lcmocka -o $@

$(BUILD)/tests:
	mkdir -p $@

# Single-job benchmarks: the integrator (scripts/bench.sh), the Lyapunov exponents' cost
# (scripts/bench_lyapunov.sh) and one shooting Newton iteration's (scripts/bench_shoot.sh).
bench: $(BUILD)/bench_sim $(BUILD)/bench_lyapunov $(BUILD)/bench_shoot

$(BUILD)/bench_sim: scripts/bench_sim.c $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) -MMD -MP $< $(BUILD)/libgearsweep.a $(LDLIBS) -o $@

# Fuzz targets (tests/fuzz/): libFuzzer through clang, with ASan + UBSan.  Their objects are
# clang's own, in $(BUILD)/fuzz/obj; the rest of the build stays with $(CC) and $(CFLAGS).
# The replay drivers feed the kept inputs to the same entry functions and are built with
# $(CC), so `make check` replays them without clang.
FUZZ_CC      ?= clang
FUZZ_SECONDS ?= 60
FUZZ_CFLAGS  := -std=c11 -D_GNU_SOURCE -Wall -Wextra -Iinclude -g -O1 -fno-omit-frame-pointer \
                -fsanitize=address,undefined -fno-sanitize-recover=undefined
FUZZ_TARGETS := journal spec
FUZZ_SRC_journal := journal status
FUZZ_SRC_spec    := plan basins spec params numtext status
FUZZ_REPLAY := $(FUZZ_TARGETS:%=$(BUILD)/fuzz/replay_%)

$(BUILD)/fuzz/obj/%.o: src/%.c | $(BUILD)/fuzz/obj
	$(FUZZ_CC) $(FUZZ_CFLAGS) -MMD -MP -fsanitize=fuzzer-no-link -c $< -o $@

$(BUILD)/fuzz $(BUILD)/fuzz/obj:
	mkdir -p $@

$(BUILD)/fuzz/fuzz_journal: tests/fuzz/fuzz_journal.c $(FUZZ_SRC_journal:%=$(BUILD)/fuzz/obj/%.o)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $^ -lm -o $@

$(BUILD)/fuzz/fuzz_spec: tests/fuzz/fuzz_spec.c $(FUZZ_SRC_spec:%=$(BUILD)/fuzz/obj/%.o)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $^ -linih -lm -o $@

$(BUILD)/fuzz/replay_%: tests/fuzz/replay.c tests/fuzz/fuzz_%.c $(BUILD)/libgearsweep.a | $(BUILD)/fuzz
	$(CC) $(CFLAGS) -MMD -MP tests/fuzz/replay.c tests/fuzz/fuzz_$*.c $(BUILD)/libgearsweep.a $(LDLIBS) -o $@

# Each target for FUZZ_SECONDS from the kept seed corpus and regression inputs (new inputs go to
# $(BUILD)/fuzz/corpus/TARGET, crashes to $(BUILD)/fuzz/crash-TARGET-*; an allocation over 64 MB,
# which no input of at most 8 KB needs, counts as a crash); fuzz-ci: 20 s each.
fuzz: fuzz-cc $(FUZZ_TARGETS:%=$(BUILD)/fuzz/fuzz_%)
	@for t in $(FUZZ_TARGETS); do \
	    mkdir -p $(BUILD)/fuzz/corpus/$$t; \
	    echo "== fuzz $$t for $(FUZZ_SECONDS) s"; \
	    $(BUILD)/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=64 -max_len=8192 \
	        -print_final_stats=1 -artifact_prefix=$(BUILD)/fuzz/crash-$$t- \
	        $$(test -f tests/fuzz/$$t.dict && echo -dict=tests/fuzz/$$t.dict) \
	        $(BUILD)/fuzz/corpus/$$t tests/fuzz/corpus/$$t tests/fuzz/regress/$$t || exit 1; \
	done

fuzz-ci:
	scripts/install_deps.sh fuzz
	$(MAKE) fuzz FUZZ_SECONDS=20

fuzz-cc:
	@command -v $(FUZZ_CC) > /dev/null || { echo "make fuzz: $(FUZZ_CC) not found (Debian: apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

# What one Newton iteration of shooting costs against one period's integration; scripts/bench_shoot.sh runs it.
$(BUILD)/bench_shoot: scripts/bench_shoot.c $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) -MMD -MP $< $(BUILD)/libgearsweep.a $(LDLIBS) -o $@

# What the Lyapunov exponents cost against the job's integration; scripts/bench_lyapunov.sh runs it.
$(BUILD)/bench_lyapunov: scripts/bench_lyapunov.c $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) -MMD -MP $< $(BUILD)/libgearsweep.a $(LDLIBS) -o $@

# Set-up: install what is missing (Debian packages), then build.
deps:
	scripts/install_deps.sh build

test-deps:
	scripts/install_deps.sh build test

# Tests in two tiers (tests/README.md), run JOBS at once (default: one per CPU).
# check: the fast tier.  check-slow: the slow tier (the statistical tests at full size).
# test, the README's command: the optimised SUNDIALS first (make sundials: built once into
# build/sundials and kept there), then both tiers in one plain pass (each test once, a test
# of both tiers at its slow size), then the fast tier under ASan + UBSan, all linked with it.
test: test-deps
	$(MAKE) sundials
	$(MAKE) check-all
	$(MAKE) check-sanitize

TEST_PROGRAMS := $(BUILD)/gearsweep $(TEST_BIN) $(FUZZ_REPLAY)
check: $(TEST_PROGRAMS)
	scripts/run_tests.sh -t fast $(BUILD)

check-slow: $(TEST_PROGRAMS)
	scripts/run_tests.sh -t slow $(BUILD)

check-all: $(TEST_PROGRAMS)
	scripts/run_tests.sh -t all $(BUILD)

# The tests that need root, the network and minutes (scripts/fresh_check.sh interrupted;
# the results on Debian's SUNDIALS against the optimised one's).  CI runs each on its own:
# the first in the background beside make test (.ci/run), the second as make test-sundials.
check-ci:
	scripts/run_tests.sh -t ci $(BUILD)

# Debian's SUNDIALS and the optimised one give byte-identical results on the reference runs
# (tests/test_sundials_builds.sh, of the ci tier: it builds the program against both).
test-sundials: test-deps
	scripts/run_tests.sh $(BUILD) test_sundials_builds

# The scripts/slurm/ files on a one-node SLURM cluster that the test starts on this host, as
# root, under a temporary directory (installs slurm-wlm and munge if missing); not part of test.
test-slurm: $(BUILD)/gearsweep
	scripts/install_deps.sh slurm
	tests/slurm/test_slurm.sh $(BUILD)

# AddressSanitizer + UndefinedBehaviorSanitizer build of everything, in its own directory.
check-sanitize:
	$(MAKE) BUILD=build/sanitize CFLAGS="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined" \
	    GS_SANITIZE=1 check

# Regenerate the generated parts of the docs from their sources: sweeps/README.md's parameter
# table and scripts/params.json (the key table the scripts read) from the program,
# results/hbm/README.md's bifurcation paragraph from results/hbm/bifurcations.md.
readme: $(BUILD)/gearsweep
	scripts/update_readme.sh $(BUILD)/gearsweep

# The README's first command: set up (with the plotting packages), build, then
# scripts/demo.sh: run sweeps/demo.ini (400–4000 r/min, up and down, λ₁) with its progress,
# show its speed ranges by dynamics and period and the paths of its bifurcation diagram
# (λ₁ under it) and amplitude curves.
demo:
	@echo "== demo: installing the Debian packages that are missing (scripts/install_deps.sh build plot)"
	@scripts/install_deps.sh build plot
	@echo "== demo: building $(BUILD)/gearsweep"
	@$(MAKE) --no-print-directory $(BUILD)/gearsweep
	@scripts/demo.sh $(BUILD)/gearsweep $(BUILD)/demo

# Figures of a result directory (sim, run or hbm): make plot RUN=DIR [PLOT_KIND=bifurcation]
# [PLOT_ARGS='--coord z_p'].  Installs python3-numpy and python3-matplotlib if missing.
PLOT_KIND ?= all
# The plots need numpy and matplotlib importable by /usr/bin/python3 (however installed).
PLOT_PYTHON_OK = /usr/bin/python3 -c 'import numpy, matplotlib' 2>/dev/null
plot:
	@test -n "$(RUN)" || { echo "usage: make plot RUN=DIR [PLOT_KIND=all|bifurcation|amplitude|time|spectrum|phase|map|frf] [PLOT_ARGS=...]" >&2; exit 2; }
	@$(PLOT_PYTHON_OK) || scripts/install_deps.sh plot
	/usr/bin/python3 scripts/plot.py $(PLOT_KIND) $(RUN) $(PLOT_ARGS)

# The reproduction report of the paper's study (MODEL.md §10): runs sweeps/paper/*.ini
# into $(BUILD)/paper, writes results/paper/REPORT.md with its CSVs and PNGs (about 1 min on 2 cores).
paper: $(BUILD)/gearsweep
	@$(PLOT_PYTHON_OK) || scripts/install_deps.sh plot
	/usr/bin/python3 scripts/paper_report.py --bin $(BUILD)/gearsweep --build $(BUILD)/paper --out results/paper

# Install the program: make install [PREFIX=/usr/local] [DESTDIR=staging root].
PREFIX  ?= /usr/local
BINDIR  ?= $(PREFIX)/bin
install: $(BUILD)/gearsweep
	install -d $(DESTDIR)$(BINDIR)
	install -m 755 $(BUILD)/gearsweep $(DESTDIR)$(BINDIR)/gearsweep

uninstall:
	rm -f $(DESTDIR)$(BINDIR)/gearsweep

clean:
	rm -rf build

# The header dependencies that -MMD recorded (none before the first build).
-include $(wildcard $(BUILD)/obj/*.d $(BUILD)/tests/*.d $(BUILD)/fuzz/*.d $(BUILD)/fuzz/obj/*.d $(BUILD)/*.d)

FORCE:

.PHONY: all sundials FORCE clean install uninstall readme demo deps test-deps test test-sundials test-slurm check check-slow check-all check-ci check-sanitize bench plot paper fuzz fuzz-ci fuzz-cc
