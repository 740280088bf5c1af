/* status.c — names, texts and exit codes of gs_status, all from GS_STATUS_LIST. */
#include "status.h"

#include <stdarg.h>
#include <stdio.h>

static const char *const status_names[] = {
#define GS_STATUS_NAME(code, exitcode, name, text) name,
    GS_STATUS_LIST(GS_STATUS_NAME)
#undef GS_STATUS_NAME
};
static const char *const status_texts[] = {
#define GS_STATUS_TEXT(code, exitcode, name, text) text,
    GS_STATUS_LIST(GS_STATUS_TEXT)
#undef GS_STATUS_TEXT
};
static const int status_exit_codes[] = {
#define GS_STATUS_EXIT(code, exitcode, name, text) exitcode,
    GS_STATUS_LIST(GS_STATUS_EXIT)
#undef GS_STATUS_EXIT
};

const char *gs_status_name(gs_status s)
{
    return (s >= 0 && s < GS_STATUS_COUNT) ? status_names[s] : "unknown";
}

const char *gs_status_text(gs_status s)
{
    return (s >= 0 && s < GS_STATUS_COUNT) ? status_texts[s] : "unknown status";
}

int gs_status_exit_code(gs_status s)
{
    return (s >= 0 && s < GS_STATUS_COUNT) ? status_exit_codes[s] : 1;
}

gs_status gs_fail(char *err, size_t errlen, gs_status s, const char *fmt, ...)
{
    if (err && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return s;
}
