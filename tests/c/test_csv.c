/* tests/c/test_csv.c — the plain-C CSV reader and writer (edl/csv.h).
 * Fixtures are written to /tmp with mkstemp by the test itself. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "edl/csv.h"

/* ---- log capture --------------------------------------------------------- */
static char last_msg[4096];
static int nmsg;

static void capture(void *user, edl_log_level level, const char *msg) {
    (void)user;
    (void)level;
    nmsg++;
    snprintf(last_msg, sizeof last_msg, "%s", msg);
}

static edl_log new_log(void) {
    edl_log l;
    l.fn = capture;
    l.user = NULL;
    l.nerrors = 0;
    last_msg[0] = '\0';
    nmsg = 0;
    return l;
}

/* ---- fixtures -------------------------------------------------------------- */
#define MAX_FIXTURES 64
static char fixtures[MAX_FIXTURES][64];
static int nfixtures;

static const char *fixture(const char *content) {
    char *path = fixtures[nfixtures++];
    int fd;
    size_t n = strlen(content);
    snprintf(path, 64, "/tmp/edl_test_csv_XXXXXX");
    fd = mkstemp(path);
    if (fd < 0 || write(fd, content, n) != (ssize_t)n) {
        perror("fixture");
        exit(2);
    }
    close(fd);
    return path;
}

static void remove_fixtures(void) {
    int i;
    for (i = 0; i < nfixtures; i++) unlink(fixtures[i]);
}

/* The file must be refused with one error naming path:line and containing
 * what (when not NULL). */
static void expect_refused(const char *tag, const char *content, int line, const char *what) {
    edl_log log = new_log();
    const char *path = fixture(content);
    edl_csv *c = edl_csv_load(path, &log);
    char where[128];
    if (line > 0)
        snprintf(where, sizeof where, "%s:%d: ", path, line);
    else
        snprintf(where, sizeof where, "%s", path);
    CHECK(c == NULL, "%s: accepted", tag);
    CHECK(log.nerrors == 1, "%s: %d errors logged", tag, log.nerrors);
    CHECK(strstr(last_msg, where) == last_msg, "%s: message '%s' does not start with '%s'", tag,
          last_msg, where);
    if (what) CHECK(strstr(last_msg, what) != NULL, "%s: message '%s' lacks '%s'", tag, last_msg, what);
    CHECK(strchr(last_msg, '\r') == NULL && strchr(last_msg, '\n') == NULL,
          "%s: line break in message '%s'", tag, last_msg);
    edl_csv_free(c);
}

/* ---- reader ------------------------------------------------------------------ */
static void test_parse_basic(void) {
    const char *text =
        "# engine: test\r\n"
        "#second comment\r\n"
        "\r\n"
        "  \"time\" , \"a,b\" ,\"q\"\"x\",  plain name  \r\n" /* line 4 */
        "0,1,2,3\r\n"                                        /* line 5 */
        "# between rows\r\n"
        "   \r\n"
        " 1 , 2.5 ,\t3e2 , -4\r\n"                           /* line 8 */
        "2,0x10,-0.125,1e-300";                              /* line 9, no final newline */
    edl_log log = new_log();
    const char *path = fixture(text);
    edl_csv *c = edl_csv_load(path, &log);
    const double *col;
    CHECK(c != NULL, "load failed: %s", last_msg);
    if (!c) return;
    CHECK(log.nerrors == 0, "errors: %s", last_msg);
    CHECK(edl_csv_ncols(c) == 4, "ncols %d", edl_csv_ncols(c));
    CHECK(edl_csv_nrows(c) == 3, "nrows %d", edl_csv_nrows(c));
    CHECK(strcmp(edl_csv_header(c, 0), "time") == 0, "'%s'", edl_csv_header(c, 0));
    CHECK(strcmp(edl_csv_header(c, 1), "a,b") == 0, "'%s'", edl_csv_header(c, 1));
    CHECK(strcmp(edl_csv_header(c, 2), "q\"x") == 0, "'%s'", edl_csv_header(c, 2));
    CHECK(strcmp(edl_csv_header(c, 3), "plain name") == 0, "'%s'", edl_csv_header(c, 3));
    CHECK(edl_csv_header(c, 4) == NULL, "header past the end");
    CHECK(edl_csv_find(c, "a,b") == 1, "find a,b");
    CHECK(edl_csv_find(c, "nope") == -1, "find nope");
    CHECK(strcmp(edl_csv_comments(c), " engine: test\nsecond comment") == 0, "comments '%s'",
          edl_csv_comments(c));
    CHECK(strcmp(edl_csv_name(c), path) == 0, "name '%s'", edl_csv_name(c));
    CHECK(edl_csv_header_line(c) == 4, "header line %d", edl_csv_header_line(c));
    CHECK(edl_csv_line(c, 0) == 5, "line %d", edl_csv_line(c, 0));
    CHECK(edl_csv_line(c, 1) == 8, "line %d", edl_csv_line(c, 1));
    CHECK(edl_csv_line(c, 2) == 9, "line %d", edl_csv_line(c, 2));
    CHECK(edl_csv_value(c, 1, 1) == 2.5, "%g", edl_csv_value(c, 1, 1));
    CHECK(edl_csv_value(c, 1, 2) == 300.0, "%g", edl_csv_value(c, 1, 2));
    CHECK(edl_csv_value(c, 1, 3) == -4.0, "%g", edl_csv_value(c, 1, 3));
    CHECK(edl_csv_value(c, 2, 1) == 16.0, "%g", edl_csv_value(c, 2, 1));
    CHECK(edl_csv_value(c, 2, 3) == 1e-300, "%g", edl_csv_value(c, 2, 3));
    /* columns are contiguous */
    col = edl_csv_col(c, 2);
    CHECK(col && col[0] == 2.0 && col[1] == 300.0 && col[2] == -0.125, "column 2 not contiguous");
    col = edl_csv_col(c, 0);
    CHECK(col && col[0] == 0.0 && col[1] == 1.0 && col[2] == 2.0, "column 0 not contiguous");
    CHECK(edl_csv_col(c, 4) == NULL, "col past the end");
    CHECK(edl_csv_check_increasing(c, 0, &log) == 0, "time increasing: %s", last_msg);

    /* require */
    CHECK(edl_csv_require(c, "time", "the time axis", &log) == 0, "require time");
    CHECK(log.nerrors == 0, "require logged");
    CHECK(edl_csv_require(c, "n_e", "the engine speed input", &log) == -1, "require n_e");
    CHECK(log.nerrors == 1, "require n_e: %d errors", log.nerrors);
    {
        char want[256];
        snprintf(want, sizeof want, "%s: missing column 'n_e' (needed for the engine speed input)",
                 path);
        CHECK(strcmp(last_msg, want) == 0, "message '%s'", last_msg);
    }
    edl_csv_free(c);
}

static void test_parse_memory(void) {
    /* LF only, no comments, parse from memory with a given name */
    const char *text = "x,y\n1,2\n3,4\n";
    edl_log log = new_log();
    edl_csv *c = edl_csv_parse(text, strlen(text), "mem.csv", &log);
    CHECK(c != NULL, "parse: %s", last_msg);
    if (!c) return;
    CHECK(edl_csv_nrows(c) == 2 && edl_csv_ncols(c) == 2, "shape");
    CHECK(strcmp(edl_csv_comments(c), "") == 0, "comments '%s'", edl_csv_comments(c));
    CHECK(edl_csv_value(c, 1, 1) == 4.0, "value");
    CHECK(edl_csv_line(c, 1) == 3, "line");
    edl_csv_free(c);

    /* only the given length is read */
    c = edl_csv_parse("x,y\n1,2\n3,oops", 8, "mem.csv", &log);
    CHECK(c && edl_csv_nrows(c) == 1, "len not respected");
    edl_csv_free(c);

    /* header without rows is a valid, empty table */
    c = edl_csv_parse("# c\nx,y\n", 8, "empty.csv", &log);
    CHECK(c && edl_csv_nrows(c) == 0 && edl_csv_ncols(c) == 2, "empty table");
    CHECK(c && edl_csv_col(c, 1) != NULL, "column of an empty table is NULL");
    edl_csv_free(c);

    /* a parse error names the given name */
    log = new_log();
    c = edl_csv_parse("x,y\n1,z\n", 8, "mem.csv", &log);
    CHECK(c == NULL && strstr(last_msg, "mem.csv:2: ") == last_msg, "message '%s'", last_msg);
}

static void test_check_increasing(void) {
    const char *path = fixture("# cycle\ntime,u\n0,1\n1,1\n\n# pause\n1,2\n2,3\n");
    edl_log log = new_log();
    edl_csv *c = edl_csv_load(path, &log);
    char want[256];
    CHECK(c != NULL, "load: %s", last_msg);
    if (!c) return;
    CHECK(edl_csv_check_increasing(c, 0, &log) == -1, "repeated time accepted");
    snprintf(want, sizeof want, "%s:7: column 'time' not increasing (1 after 1)", path);
    CHECK(strcmp(last_msg, want) == 0, "message '%s', want '%s'", last_msg, want);
    CHECK(log.nerrors == 1, "errors %d", log.nerrors);
    edl_csv_free(c);

    path = fixture("time,u\n0,1\n2.5,1\n1.25,2\n");
    log = new_log();
    c = edl_csv_load(path, &log);
    CHECK(c && edl_csv_check_increasing(c, 0, &log) == -1, "decreasing time accepted");
    snprintf(want, sizeof want, "%s:4: column 'time' not increasing (1.25 after 2.5)", path);
    CHECK(strcmp(last_msg, want) == 0, "message '%s', want '%s'", last_msg, want);
    edl_csv_free(c);
}

static void test_refusals(void) {
    expect_refused("non-numeric", "# c\nx,y\n1,2\n3,abc\n", 4, "column 'y': 'abc' is not a number");
    expect_refused("partly numeric", "x,y\n1,2x\n", 2, "column 'y': '2x' is not a number");
    expect_refused("empty cell", "x,y\n1,2\n,3\n", 3, "column 'x': '' is not a number");
    expect_refused("quoted number", "x,y\n1,\"2\"\n", 2, "is not a number");
    expect_refused("nan", "x,y\n1,nan\n", 2, "column 'y': 'nan' is not finite");
    expect_refused("inf", "x,y\n1,2\n-inf,3\n", 3, "column 'x': '-inf' is not finite");
    expect_refused("overflow", "x,y\n1,1e999\n", 2, "is not finite");
    expect_refused("too few", "x,y,z\n1,2,3\n\n1,2\n", 4, "too few");
    expect_refused("too many", "x,y\n# c\n1,2,3\n", 3, "too many");
    expect_refused("crlf line", "x,y\r\n1,2\r\n3,zz\r\n", 3, "'zz' is not a number");
    expect_refused("empty header", "# c\nx,,z\n1,2,3\n", 2, "empty header");
    expect_refused("empty quoted header", "x, \"\" ,z\n", 1, "empty header");
    expect_refused("trailing comma", "#a\n#b\n\nx,y,\n", 4, "empty header");
    expect_refused("duplicate", "#a\n#b\nx,y, x\n1,2,3\n", 3, "duplicate column name 'x'");
    expect_refused("no header", "# only comments\n\n#more\n", 3, "no header");
    expect_refused("empty file", "", 0, "no header");
    expect_refused("unterminated quote", "#c\n\"x,y\n1,2\n", 2, "unterminated quote");
    expect_refused("text after quote", "\"x\"y,z\n", 1, "after the quoted name");
    {
        edl_log log = new_log();
        edl_csv *c = edl_csv_load("/tmp/edl_no_such_dir/none.csv", &log);
        CHECK(c == NULL, "missing file loaded");
        CHECK(strstr(last_msg, "/tmp/edl_no_such_dir/none.csv: ") == last_msg, "message '%s'",
              last_msg);
        CHECK(log.nerrors == 1, "errors %d", log.nerrors);
    }
}

/* ---- writer -------------------------------------------------------------------- */
static double sig10(double v) {
    char buf[64];
    snprintf(buf, sizeof buf, "%.10g", v);
    return strtod(buf, NULL);
}

static void test_writer(void) {
    const char *names[] = {"time", "a,b", "say \"hi\"", "plain", "#x", " padded "};
    const double rows[4][6] = {
        {0, 1.0, -2.5, 3.14159265358979, 1e300, -1e-300},
        {0.1, 1.2345678901234, 987654321.123456, -0.0, 6.02214076e23, 1.0 / 3.0},
        {0.2, -7, 2.0 / 3.0, 123456789012345.0, 5e-324, 42},
        {0.30000000000000004, 1e-5, 1e5, -1e10, 2.2250738585072014e-308, 0.5}};
    char path[64] = "/tmp/edl_test_csvw_XXXXXX";
    int fd = mkstemp(path), i, j;
    edl_log log = new_log();
    edl_csv_writer *w;
    edl_csv *c;
    if (fd < 0) {
        perror("mkstemp");
        exit(2);
    }
    close(fd);
    snprintf(fixtures[nfixtures++], 64, "%s", path);

    w = edl_csv_writer_open(path, 6, names, &log);
    CHECK(w != NULL, "open: %s", last_msg);
    if (!w) return;
    for (i = 0; i < 2; i++) CHECK(edl_csv_writer_row(w, rows[i]) == 0, "row %d: %s", i, last_msg);

    /* rows are flushed whole: the file reads back before the writer closes */
    c = edl_csv_load(path, &log);
    CHECK(c && edl_csv_nrows(c) == 2, "open file: %d rows", c ? edl_csv_nrows(c) : -1);
    edl_csv_free(c);

    /* a non-finite value is refused and nothing of the row is written */
    {
        double bad[6] = {0.25, 1, 2, NAN, 4, 5};
        int before = log.nerrors;
        CHECK(edl_csv_writer_row(w, bad) == -1, "NaN row written");
        CHECK(log.nerrors == before + 1, "NaN row not logged");
        CHECK(strstr(last_msg, "row 3: column 'plain' is not finite") != NULL, "message '%s'", last_msg);
        c = edl_csv_load(path, &log);
        CHECK(c && edl_csv_nrows(c) == 2, "after NaN row: file not readable or changed");
        edl_csv_free(c);
    }
    for (i = 2; i < 4; i++) CHECK(edl_csv_writer_row(w, rows[i]) == 0, "row %d: %s", i, last_msg);
    CHECK(edl_csv_writer_close(w) == 0, "close: %s", last_msg);

    log = new_log();
    c = edl_csv_load(path, &log);
    CHECK(c != NULL, "read back: %s", last_msg);
    if (!c) return;
    CHECK(edl_csv_ncols(c) == 6 && edl_csv_nrows(c) == 4, "shape %dx%d", edl_csv_nrows(c),
          edl_csv_ncols(c));
    for (j = 0; j < 6 && j < edl_csv_ncols(c); j++)
        CHECK(strcmp(edl_csv_header(c, j), names[j]) == 0, "name %d: '%s' vs '%s'", j,
              edl_csv_header(c, j), names[j]);
    for (i = 0; i < 4 && i < edl_csv_nrows(c); i++)
        for (j = 0; j < 6 && j < edl_csv_ncols(c); j++) {
            double v = edl_csv_value(c, i, j);
            /* exactly the 10-significant-digit rounding of what was written */
            CHECK(v == sig10(rows[i][j]), "row %d col %d: %.17g vs %.17g", i, j, v,
                  sig10(rows[i][j]));
            CHECK_REL(v, rows[i][j], 5e-10, 1e-300);
        }
    edl_csv_free(c);

    /* the raw text: quoting only where needed, LF line ends */
    {
        FILE *f = fopen(path, "rb");
        char line[512];
        CHECK(f && fgets(line, sizeof line, f), "reopen");
        if (f) {
            CHECK(strcmp(line, "time,\"a,b\",\"say \"\"hi\"\"\",plain,#x,\" padded \"\n") == 0,
                  "header line '%s'", line);
            CHECK(fgets(line, sizeof line, f) && strcmp(line, "0,1,-2.5,3.141592654,1e+300,-1e-300\n") == 0,
                  "row line '%s'", line);
            fclose(f);
        }
    }

    /* refused names */
    {
        const char *dup[] = {"a", "b", "a"};
        const char *empty[] = {"a", ""};
        const char *first_hash[] = {"#time", "u"};
        log = new_log();
        CHECK(edl_csv_writer_open(path, 3, dup, &log) == NULL, "duplicate names accepted");
        CHECK(strstr(last_msg, "duplicate") != NULL, "message '%s'", last_msg);
        CHECK(edl_csv_writer_open(path, 2, empty, &log) == NULL, "empty name accepted");
        CHECK(log.nerrors == 2, "errors %d", log.nerrors);
        CHECK(edl_csv_writer_open("/tmp/edl_no_such_dir/out.csv", 2, first_hash, &log) == NULL,
              "unwritable path accepted");
        CHECK(strstr(last_msg, "/tmp/edl_no_such_dir/out.csv") == last_msg, "message '%s'",
              last_msg);
        /* a first name starting with '#' is quoted so the header is not a comment */
        w = edl_csv_writer_open(path, 2, first_hash, &log);
        CHECK(w != NULL, "open");
        CHECK(edl_csv_writer_close(w) == 0, "close");
        c = edl_csv_load(path, &log);
        CHECK(c && strcmp(edl_csv_header(c, 0), "#time") == 0, "#time not read back");
        edl_csv_free(c);
    }
}

int main(void) {
    test_parse_basic();
    test_parse_memory();
    test_check_increasing();
    test_refusals();
    test_writer();
    remove_fixtures();
    return check_done();
}
