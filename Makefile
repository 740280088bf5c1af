# gearsweep — build, test and run.  `make` builds build/gearsweep.
CC      ?= cc
CFLAGS  ?= -O2 -g
override CFLAGS += -std=c11 -D_GNU_SOURCE -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -fopenmp -Iinclude
LDLIBS  = -lsundials_kinsol -lsundials_arkode -lsundials_cvode -lsundials_nvecserial -lsundials_sunlinsoldense \
          -lsundials_sunmatrixdense -lsundials_generic -lfftw3_threads -lfftw3 -linih -llapack -lm
BUILD   ?= build

LIB_SRC := $(filter-out src/main.c,$(wildcard src/*.c))
LIB_OBJ := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)

all: $(BUILD)/gearsweep

TEST_SRC := $(wildcard tests/test_*.c)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)

$(BUILD)/obj/%.o: src/%.c $(wildcard include/*.h) | $(BUILD)/obj
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/obj:
	mkdir -p $@

$(BUILD)/libgearsweep.a: $(LIB_OBJ)
	ar rcs $@ $^

$(BUILD)/gearsweep: $(BUILD)/obj/main.o $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) $^ $(LDLIBS) -o $@

$(BUILD)/tests/%: tests/%.c $(wildcard tests/*.h) $(BUILD)/libgearsweep.a | $(BUILD)/tests
	$(CC) $(CFLAGS) -Itests $< $(BUILD)/libgearsweep.a $(LDLIBS) -lcmocka -o $@

$(BUILD)/tests:
	mkdir -p $@

# Single-job benchmark of the integrator (issue 2); scripts/bench.sh runs it.
bench: $(BUILD)/bench_sim

$(BUILD)/bench_sim: scripts/bench_sim.c $(BUILD)/libgearsweep.a
	$(CC) $(CFLAGS) $< $(BUILD)/libgearsweep.a $(LDLIBS) -o $@

# Set-up: install what is missing (Debian packages), then build.
deps:
	scripts/install_deps.sh build

test-deps:
	scripts/install_deps.sh build test

# The README's test command: every unit and CLI test, then the same under ASan + UBSan.
test: test-deps
	$(MAKE) check
	$(MAKE) check-sanitize

check: $(BUILD)/gearsweep $(TEST_BIN)
	scripts/run_tests.sh $(BUILD)

# AddressSanitizer + UndefinedBehaviorSanitizer build of everything, in its own directory.
check-sanitize:
	$(MAKE) BUILD=build/sanitize CFLAGS="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined" \
	    GS_SANITIZE=1 check

# Regenerate the README's parameter table from the program.
readme: $(BUILD)/gearsweep
	scripts/update_readme.sh $(BUILD)/gearsweep

# The README's first command: set up (with the plotting packages), build, run the smoke sweep
# and show its table and the paths of its bifurcation diagram and amplitude curve.
demo:
	scripts/install_deps.sh build plot
	$(MAKE) $(BUILD)/gearsweep
	rm -rf $(BUILD)/demo
	$(BUILD)/gearsweep run sweeps/smoke.ini -o $(BUILD)/demo
	@echo; echo "== $(BUILD)/demo/summary.csv: sweeps/smoke.ini (speed x bearing clearance)"
	@scripts/summary_table.py $(BUILD)/demo/summary.csv
	@echo; echo "== figures of the same sweep (scripts/plot.py; make plot RUN=$(BUILD)/demo draws them all)"
	@/usr/bin/python3 scripts/plot.py bifurcation $(BUILD)/demo
	@/usr/bin/python3 scripts/plot.py amplitude $(BUILD)/demo

# Figures of a result directory (sim or run): make plot RUN=DIR [PLOT_KIND=bifurcation]
# [PLOT_ARGS='--coord z_p'].  Installs python3-numpy and python3-matplotlib if missing.
PLOT_KIND ?= all
plot:
	@test -n "$(RUN)" || { echo "usage: make plot RUN=DIR [PLOT_KIND=all|bifurcation|amplitude|time|spectrum|phase|map] [PLOT_ARGS=...]" >&2; exit 2; }
	scripts/install_deps.sh plot
	/usr/bin/python3 scripts/plot.py $(PLOT_KIND) $(RUN) $(PLOT_ARGS)

# The reproduction report of the paper's study (MODEL.md §10, issue 4): runs sweeps/paper/*.ini
# into $(BUILD)/paper, writes results/paper/REPORT.md with its CSVs and PNGs (about 1 min on 2 cores).
paper: $(BUILD)/gearsweep
	scripts/install_deps.sh plot
	/usr/bin/python3 scripts/paper_report.py --bin $(BUILD)/gearsweep --build $(BUILD)/paper --out results/paper

clean:
	rm -rf build

.PHONY: all clean readme demo deps test-deps test check check-sanitize bench plot paper
