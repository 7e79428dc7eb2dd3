/* test_fuzz_regressions — replays every input in tests/fuzz-regressions/<harness>/
 * (crashes and hangs found by `make fuzz`, plus hand-made hostile inputs)
 * through the same entry functions as the libFuzzer harnesses
 * (tests/fuzz/entries.h), without libFuzzer.  A regression crashes or aborts
 * this program; under `make test-asan` ASan/UBSan report it.  Files whose
 * name starts with "ok-" must be accepted, "bad-" refused; others just must
 * not crash.  Each input runs in a child process, so a crash names its file
 * and the replay goes on.  "open-" files reproduce a core bug not fixed yet
 * (docs/reliability.md): they are expected to crash (reported, not counted
 * as failures) and fail the test once they no longer do (drop the prefix).
 * A leak ("leak" in the name) shows only under LeakSanitizer: without it
 * an open- leak input just has to run cleanly.
 * The can/ inputs are replayed by tests/fuzz/fuzz_can.py --replay, from
 * tests/python/test_faults.py. */
#include <dirent.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include "check.h"
#include "../fuzz/entries.h"

#if defined(__SANITIZE_ADDRESS__)
#define HAVE_LSAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HAVE_LSAN 1
#endif
#endif
#ifndef HAVE_LSAN
#define HAVE_LSAN 0
#endif

typedef int (*entry_fn)(const uint8_t *, size_t);

static int replay_dir(const char *harness, entry_fn fn) {
    char dir[256];
    snprintf(dir, sizeof dir, "tests/fuzz-regressions/%s", harness);
    DIR *d = opendir(dir);
    if (!d) return 0;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.' || !strcmp(de->d_name, "README")) continue;
        char path[600];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        FILE *f = fopen(path, "rb");
        CHECK(f != NULL, "open %s", path);
        if (!f) continue;
        fseek(f, 0, SEEK_END);
        long len = ftell(f);
        fseek(f, 0, SEEK_SET);
        uint8_t *buf = malloc(len > 0 ? (size_t)len : 1);
        size_t got = len > 0 ? fread(buf, 1, (size_t)len, f) : 0;
        fclose(f);
        fflush(stdout);
        fflush(stderr);
        pid_t pid = fork();
        if (pid == 0) {
            int accepted = fn(buf, got);
            free(buf);
            exit(accepted ? 10 : 11); /* exit, not _exit: LeakSanitizer runs at exit */
        }
        free(buf);
        int st = 0;
        waitpid(pid, &st, 0);
        int clean = WIFEXITED(st) && (WEXITSTATUS(st) == 10 || WEXITSTATUS(st) == 11);
        int accepted = clean && WEXITSTATUS(st) == 10;
        int detectable = HAVE_LSAN || !strstr(de->d_name, "leak");
        if (!strncmp(de->d_name, "open-", 5) && detectable) {
            CHECK(!clean, "%s: no longer crashes: the bug is fixed, rename it without 'open-'", path);
            if (!clean) printf("%s: known open bug still reproduces (status %d)\n", path, st);
        } else
            CHECK(clean, "%s: crashed (%s %d)", path, WIFSIGNALED(st) ? "signal" : "exit status",
                  WIFSIGNALED(st) ? WTERMSIG(st) : WEXITSTATUS(st));
        if (clean && !strncmp(de->d_name, "ok-", 3)) CHECK(accepted, "%s: expected to be accepted", path);
        if (clean && !strncmp(de->d_name, "bad-", 4)) CHECK(!accepted, "%s: expected to be refused", path);
        n++;
    }
    closedir(d);
    printf("%s: %d inputs replayed\n", harness, n);
    return n;
}

int main(void) {
    int n = replay_dir("csv", fuzz_csv_one) + replay_dir("table", fuzz_table_one) +
            replay_dir("model", fuzz_model_one);
    CHECK(n > 0, "no regression inputs found (run from the repository root)");
    return check_done();
}
