/* tests/c/check.h — minimal assertions for the C tests.  Each test program
 * prints one line per failed check and "check: N passed, N failed" last;
 * it exits non-zero when anything failed. */
#ifndef EDL_TEST_CHECK_H
#define EDL_TEST_CHECK_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check_pass_, check_fail_;

#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        if (cond) check_pass_++;                                             \
        else {                                                               \
            check_fail_++;                                                   \
            fprintf(stderr, "%s:%d: FAIL %s: ", __FILE__, __LINE__, #cond);  \
            fprintf(stderr, __VA_ARGS__);                                    \
            fputc('\n', stderr);                                             \
        }                                                                    \
    } while (0)

/* |a - b| <= rel * max(|b|, floor) */
#define CHECK_REL(a, b, rel, floor_)                                          \
    do {                                                                      \
        double a_ = (a), b_ = (b);                                            \
        double s_ = fabs(b_) > (floor_) ? fabs(b_) : (floor_);                \
        CHECK(fabs(a_ - b_) <= (rel) * s_, "%s = %.12g, expected %.12g (rel %.3g)", \
              #a, a_, b_, fabs(a_ - b_) / s_);                                \
    } while (0)

static int check_done(void) {
    printf("check: %d passed, %d failed\n", check_pass_, check_fail_);
    return check_fail_ ? 1 : 0;
}

/* Paths for tests run from the repository root by tests/run_all.sh. */
#define TEST_DATA(p) ("data/" p)
#endif
