/*
 * media.c — ideal-gas species data (NASA 7-coefficient polynomials) and the
 * mixture media of edl/media.h.
 *
 * Species (per unit mass, R_i = R_u / M_i), NASA 7-term form as in
 * McBride, Gordon & Reno, NASA TM-4513 (1993), and Cantera's NasaPoly2:
 *   cp/R  = a1 + a2 T + a3 T^2 + a4 T^3 + a5 T^4
 *   h/(RT) = a1 + a2 T/2 + a3 T^2/3 + a4 T^3/4 + a5 T^4/5 + a6/T
 *   s/R   = a1 ln T + a2 T + a3 T^2/2 + a4 T^3/3 + a5 T^4/4 + a7   (at p0)
 * with the low set for T <= T_mid and the high set above (Cantera's rule;
 * outside [T_low, T_high] the polynomials are extrapolated, as Cantera does).
 *
 * Mixture of the main species with mass fractions Y (traces dropped, main
 * fractions renormalised to sum 1), mole fractions x_i = (Y_i/M_i) M:
 *   cp = sum Y_i cp_i,  h = sum Y_i h_i,  R = R_u sum Y_i/M_i,
 *   s  = sum Y_i s_i(T) - R ln(p/p0) - R sum x_i ln x_i
 * (Gibbs-Dalton ideal mixture; the last term is the entropy of mixing,
 * positive, matching Cantera's entropy_mass).
 *
 * LINEAR_CP: each species' cp is the piecewise-linear interpolant of the
 * NASA cp at the nodes T_k = 200 + 50 k K (k = 0..56, up to 3000 K), constant
 * beyond the end nodes; h and s are the exact integrals of it,
 *   h(T) = h_NASA(298.15) + int_298.15^T cp dT,
 *   s(T) = s_NASA(298.15) + int_298.15^T cp/T dT,
 * so that on a segment with cp = c0 + c1 (T - T_k):
 *   h = H_k + c0 t + c1 t^2/2,  t = T - T_k,
 * and T(h) is the positive root t = 2 d / (c0 + sqrt(c0^2 + 2 c1 d)),
 * d = h - H_k (the cancellation-free form of the quadratic formula).
 */
#include "edl/media.h"
#include "edl/csv.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- constants ------------------------------------------------------------ */

const double edl_main_molar_mass[EDL_NMAIN] = {
    28.014, /* N2  */
    31.998, /* O2  */
    44.009, /* CO2 */
    18.015, /* H2O */
    39.95   /* Ar  */
};

const char *const edl_species_symbol[EDL_NSPECIES] = {
    "N2", "O2", "CO2", "H2O", "Ar", "NOx", "soot", "HC", "CO"};

#define T_REF 298.15          /* K, anchor of the LINEAR_CP h and s */
#define LIN_T0 200.0          /* K, first grid node */
#define LIN_DT 50.0           /* K, grid spacing */
#define LIN_N 57              /* nodes: 200, 250, ..., 3000 K */
#define NEWTON_RTOL 1e-12     /* relative T tolerance of the NASA7 inversion */
#define NEWTON_MAXIT 200
#define HALLEY_RTOL 1e-5      /* a Halley step dT this small is the last (below) */

#define NAME_LEN 64

/* ---- species data ----------------------------------------------------------- */

typedef struct {
    char name[NAME_LEN];
    double M;                 /* kg/kmol */
    double R;                 /* J/(kg K) = R_u / M */
    double T_low, T_mid, T_high;
    double lo[7], hi[7];      /* a1..a7 of the low and high sets */
} nasa_species;

struct edl_species_data {
    int n;
    nasa_species *sp;
    char *path; /* for messages */
};

static const double *nasa_coef(const nasa_species *s, double T) {
    return T <= s->T_mid ? s->lo : s->hi;
}
/* 1/3 and 1/5 as multipliers: the polynomials below run at every gas
 * property, and a division there is on the Horner chain's critical path
 * (divsd, 13 cycles on Zen 1, where a multiplication takes 3) */
#define THIRD (1.0 / 3.0)
#define FIFTH (1.0 / 5.0)
static double nasa_cp_R(const double *a, double T) {
    return a[0] + T * (a[1] + T * (a[2] + T * (a[3] + T * a[4])));
}
/* h/R [K] */
static double nasa_h_R(const double *a, double T) {
    return a[5] + T * (a[0] + T * (a[1] * 0.5 + T * (a[2] * THIRD + T * (a[3] * 0.25 + T * a[4] * FIFTH))));
}
/* d(cp/R)/dT and s0/R without its a0 ln T term (the isentropic iteration's
 * ln T is the sum of its steps) */
static double nasa_dcp_R(const double *a, double T) {
    return a[1] + T * (2.0 * a[2] + T * (3.0 * a[3] + T * 4.0 * a[4]));
}
static double nasa_s_poly_R(const double *a, double T) {
    return T * (a[1] + T * (a[2] * 0.5 + T * (a[3] * THIRD + T * a[4] * 0.25))) + a[6];
}
static double nasa_s_R(const double *a, double T) {
    return a[0] * log(T) + T * (a[1] + T * (a[2] * 0.5 + T * (a[3] * THIRD + T * a[4] * 0.25))) + a[6];
}

static char *dup_str(const char *s) {
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p) memcpy(p, s, n);
    return p;
}

/* Read a whole file into memory (NUL-terminated). */
static char *read_file(const char *path, size_t *len, edl_log *log) {
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;
    if (!f) {
        edl_logf(log, EDL_LOG_ERROR, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (cap - n < 4096) {
            size_t ncap = cap ? 2 * cap : 16384;
            char *nb = realloc(buf, ncap + 1);
            if (!nb) {
                edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", path);
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        edl_logf(log, EDL_LOG_ERROR, "%s: read error", path);
        free(buf);
        fclose(f);
        return NULL;
    }
    fclose(f);
    buf[n] = '\0';
    *len = n;
    return buf;
}

/*
 * The core CSV reader takes numeric cells only, but nasa7.csv has the species
 * name in its first column.  This pre-pass copies the text unchanged except
 * that the first cell of each data row is replaced by the row's ordinal
 * (0, 1, ...) and the name kept aside; edl_csv_parse then does all the
 * parsing and validation, and its line numbers stay those of the file.
 * A line is a comment when its first non-blank character is '#', blank when
 * it holds only blanks; the first other line is the header.
 */
static char *split_names(const char *path, const char *text, size_t len, size_t *outlen,
                         char (**names)[NAME_LEN], int *nnames, edl_log *log) {
    size_t nlines = 1, i, o = 0;
    char *out;
    char(*nm)[NAME_LEN];
    int header_seen = 0, nrow = 0, line = 0;
    const char *p = text, *end = text + len;

    for (i = 0; i < len; i++)
        if (text[i] == '\n') nlines++;
    out = malloc(len + nlines * 24 + 1);
    nm = malloc(nlines * sizeof *nm);
    if (!out || !nm) {
        edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", path);
        free(out);
        free(nm);
        return NULL;
    }
    while (p < end) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        const char *le = eol ? eol : end; /* line end, without '\n' */
        const char *q = p, *c, *ns, *ne;
        line++;
        while (q < le && (*q == ' ' || *q == '\t')) q++;
        if (q == le || *q == '\r' || *q == '#' || !header_seen) {
            if (q < le && *q != '\r' && *q != '#') header_seen = 1;
            memcpy(out + o, p, (size_t)(le - p));
            o += (size_t)(le - p);
        } else {
            c = memchr(p, ',', (size_t)(le - p));
            ns = q;
            ne = c ? c : le;
            while (ne > ns && (ne[-1] == ' ' || ne[-1] == '\t' || ne[-1] == '\r')) ne--;
            if (ne - ns >= 2 && *ns == '"' && ne[-1] == '"') {
                ns++;
                ne--;
            }
            if (ne == ns) {
                edl_logf(log, EDL_LOG_ERROR, "%s:%d: empty species name", path, line);
                goto fail;
            }
            if (ne - ns >= NAME_LEN) {
                edl_logf(log, EDL_LOG_ERROR, "%s:%d: species name longer than %d characters",
                         path, line, NAME_LEN - 1);
                goto fail;
            }
            memcpy(nm[nrow], ns, (size_t)(ne - ns));
            nm[nrow][ne - ns] = '\0';
            o += (size_t)sprintf(out + o, "%d", nrow);
            nrow++;
            if (c) {
                memcpy(out + o, c, (size_t)(le - c));
                o += (size_t)(le - c);
            }
        }
        if (eol) out[o++] = '\n';
        p = eol ? eol + 1 : end;
    }
    out[o] = '\0';
    *outlen = o;
    *names = nm;
    *nnames = nrow;
    return out;
fail:
    free(out);
    free(nm);
    return NULL;
}

edl_species_data *edl_species_data_load(const char *path, edl_log *log) {
    static const char *const fixed[5] = {"species", "molar_mass_kg_per_kmol", "T_low", "T_mid",
                                         "T_high"};
    static const char *const needed = "NASA7 species data";
    edl_species_data *d = NULL;
    char *text = NULL, *mod = NULL;
    char(*names)[NAME_LEN] = NULL;
    size_t len = 0, mlen = 0;
    int nnames = 0, col[5], clo[7], chi[7], r, j, k, nrows;
    edl_csv *c = NULL;

    if (!path) {
        edl_logf(log, EDL_LOG_ERROR, "edl_species_data_load: no path");
        return NULL;
    }
    text = read_file(path, &len, log);
    if (!text) return NULL;
    mod = split_names(path, text, len, &mlen, &names, &nnames, log);
    free(text);
    if (!mod) return NULL;
    c = edl_csv_parse(mod, mlen, path, log);
    free(mod);
    if (!c) goto fail;

    for (j = 0; j < 5; j++)
        if ((col[j] = edl_csv_require(c, fixed[j], needed, log)) < 0) goto fail;
    for (j = 0; j < 7; j++) {
        char nlo[16], nhi[16];
        snprintf(nlo, sizeof nlo, "a%d_low", j + 1);
        snprintf(nhi, sizeof nhi, "a%d_high", j + 1);
        if ((clo[j] = edl_csv_require(c, nlo, needed, log)) < 0) goto fail;
        if ((chi[j] = edl_csv_require(c, nhi, needed, log)) < 0) goto fail;
    }
    nrows = edl_csv_nrows(c);
    if (nrows <= 0) {
        edl_logf(log, EDL_LOG_ERROR, "%s: no species rows", path);
        goto fail;
    }
    d = calloc(1, sizeof *d);
    if (!d || !(d->sp = calloc((size_t)nrows, sizeof *d->sp)) || !(d->path = dup_str(path))) {
        edl_logf(log, EDL_LOG_ERROR, "%s: out of memory", path);
        goto fail;
    }
    d->n = nrows;
    for (r = 0; r < nrows; r++) {
        nasa_species *s = &d->sp[r];
        int line = edl_csv_line(c, r);
        double ord = edl_csv_value(c, r, col[0]);
        if (ord != (double)r || r >= nnames) {
            /* the pre-pass and the CSV reader disagree on what a data row is */
            edl_logf(log, EDL_LOG_ERROR, "%s:%d: cannot read the species name", path, line);
            goto fail;
        }
        memcpy(s->name, names[r], NAME_LEN);
        for (k = 0; k < r; k++)
            if (strcmp(d->sp[k].name, s->name) == 0) {
                edl_logf(log, EDL_LOG_ERROR, "%s:%d: species '%s' defined twice (first on line %d)",
                         path, line, s->name, edl_csv_line(c, k));
                goto fail;
            }
        s->M = edl_csv_value(c, r, col[1]);
        s->T_low = edl_csv_value(c, r, col[2]);
        s->T_mid = edl_csv_value(c, r, col[3]);
        s->T_high = edl_csv_value(c, r, col[4]);
        for (j = 0; j < 7; j++) {
            s->lo[j] = edl_csv_value(c, r, clo[j]);
            s->hi[j] = edl_csv_value(c, r, chi[j]);
        }
        if (!(s->M > 0)) {
            edl_logf(log, EDL_LOG_ERROR, "%s:%d: species '%s': molar mass %g must be > 0", path,
                     line, s->name, s->M);
            goto fail;
        }
        if (!(s->T_low > 0 && s->T_low < s->T_mid && s->T_mid < s->T_high)) {
            edl_logf(log, EDL_LOG_ERROR,
                     "%s:%d: species '%s': need 0 < T_low < T_mid < T_high (got %g, %g, %g)",
                     path, line, s->name, s->T_low, s->T_mid, s->T_high);
            goto fail;
        }
        s->R = EDL_R_UNIVERSAL / s->M;
    }
    edl_csv_free(c);
    free(names);
    return d;
fail:
    edl_csv_free(c);
    free(names);
    edl_species_data_free(d);
    return NULL;
}

void edl_species_data_free(edl_species_data *d) {
    if (!d) return;
    free(d->sp);
    free(d->path);
    free(d);
}

int edl_species_index(const edl_species_data *d, const char *name) {
    int i;
    if (!d || !name) return -1;
    for (i = 0; i < d->n; i++)
        if (strcmp(d->sp[i].name, name) == 0) return i;
    return -1;
}

int edl_species_count(const edl_species_data *d) { return d ? d->n : 0; }

static const nasa_species *species_at(const edl_species_data *d, int i) {
    return (d && i >= 0 && i < d->n) ? &d->sp[i] : NULL;
}

const char *edl_species_name(const edl_species_data *d, int i) {
    const nasa_species *s = species_at(d, i);
    return s ? s->name : NULL;
}

double edl_species_molar_mass(const edl_species_data *d, int i) {
    const nasa_species *s = species_at(d, i);
    return s ? s->M : NAN;
}

double edl_species_cp(const edl_species_data *d, int i, double T) {
    const nasa_species *s = species_at(d, i);
    return s ? s->R * nasa_cp_R(nasa_coef(s, T), T) : NAN;
}

double edl_species_h(const edl_species_data *d, int i, double T) {
    const nasa_species *s = species_at(d, i);
    return s ? s->R * nasa_h_R(nasa_coef(s, T), T) : NAN;
}

double edl_species_s(const edl_species_data *d, int i, double T) {
    const nasa_species *s = species_at(d, i);
    return s ? s->R * nasa_s_R(nasa_coef(s, T), T) : NAN;
}

/* ---- media ----------------------------------------------------------------------- */

struct edl_medium {
    edl_medium_kind kind;
    nasa_species sp[EDL_NMAIN]; /* copies, in EDL species order */
    double inv_M[EDL_NMAIN];     /* 1/M_i */
    double tmid[EDL_NMAIN];      /* distinct T_mid values, ascending */
    int ntmid;
    /* R_i a_i,k of the set species i uses on piece p, (tmid[p-1], tmid[p]]
     * (p = ntmid: above the last T_mid), see mix_coef */
    double pa[EDL_NMAIN + 1][EDL_NMAIN][7];
    /* LINEAR_CP tables (per unit mass) at the grid nodes; sl = cp slope of
     * the segment starting at the node */
    double cp[EDL_NMAIN][LIN_N], sl[EDL_NMAIN][LIN_N], h[EDL_NMAIN][LIN_N], s[EDL_NMAIN][LIN_N];
};

/* Main mass fractions renormalised to sum 1 (traces dropped). */
static void main_fractions(const double *X, double *Y) {
    double sum = 0.0, inv;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) sum += X[i];
    inv = sum > 0 ? 1.0 / sum : NAN; /* no main species: properties undefined */
    for (i = 0; i < EDL_NMAIN; i++) Y[i] = X[i] * inv;
}

static double mix_R(const edl_medium *m, const double *Y) {
    double r = 0.0;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) r += Y[i] * m->inv_M[i];
    return EDL_R_UNIVERSAL * r;
}

/* Piece of T: (tmid[p-1], tmid[p]], p = ntmid above the last T_mid. */
static int nasa_piece(const edl_medium *m, double T) {
    int p = 0;
    while (p < m->ntmid && T > m->tmid[p]) p++;
    return p;
}

/* The mixture's NASA-7 coefficients c_k = sum_i Y_i R_i a_i,k (k < n <= 7)
 * on piece p: there h, cp and s0 of the mixture are single polynomials
 * (nasa_h_R, nasa_cp_R, nasa_s_R of c).  The k loop outside: the compiler
 * pairs the k in SSE2 registers (the species loop outside, it vectorised
 * over species, ~260 instructions of shuffles against ~70). */
static void mix_coef(const edl_medium *m, const double *Y, int p, int n, double *restrict c) {
    const double(*r)[7] = m->pa[p];
    for (int k = 0; k < n; k++) {
        double a = Y[0] * r[0][k];
        for (int i = 1; i < EDL_NMAIN; i++) a += Y[i] * r[i][k];
        c[k] = a;
    }
}

/* NASA7 mixture h and cp (either pointer may be NULL) from the mixture
 * polynomial of T's piece, the one the inversions iterate on, so that their
 * properties are these to the bit.  The fast truck's first 600 s: 114
 * instructions a call (241 species by species). */
static void nasa_mix(const edl_medium *m, const double *Y, double T, double *h, double *cp) {
    double c[7];
    mix_coef(m, Y, nasa_piece(m, T), 6, c);
    if (h) *h = nasa_h_R(c, T);
    if (cp) *cp = nasa_cp_R(c, T);
}

static double nasa_mix_s(const edl_medium *m, const double *Y, double T) {
    double ss = 0.0;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) {
        const nasa_species *s = &m->sp[i];
        ss += Y[i] * s->R * nasa_s_R(nasa_coef(s, T), T);
    }
    return ss;
}

/* Mixture h at grid node k of the LINEAR_CP tables. */
static double lin_node_h(const edl_medium *m, const double *Y, int k) {
    double hs = 0.0;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) hs += Y[i] * m->h[i][k];
    return hs;
}

/* LINEAR_CP mixture h, cp, s(p0) at T (any output pointer may be NULL). */
static void lin_mix(const edl_medium *m, const double *Y, double T, double *h, double *cp,
                    double *s) {
    double c0 = 0.0, c1 = 0.0, H = 0.0, S = 0.0, Tk, t;
    int i, k;
    const double Tmax = LIN_T0 + (LIN_N - 1) * LIN_DT;
    if (T >= LIN_T0 && T < Tmax) {
        k = (int)((T - LIN_T0) / LIN_DT);
        if (k > LIN_N - 2) k = LIN_N - 2;
    } else {
        k = T < LIN_T0 ? 0 : LIN_N - 1; /* constant cp beyond the grid */
    }
    Tk = LIN_T0 + k * LIN_DT;
    t = T - Tk;
    for (i = 0; i < EDL_NMAIN; i++) {
        c0 += Y[i] * m->cp[i][k];
        c1 += Y[i] * m->sl[i][k]; /* zero at the last node */
        H += Y[i] * m->h[i][k];
        S += Y[i] * m->s[i][k];
    }
    if (T < LIN_T0) c1 = 0.0;
    if (cp) *cp = c0 + c1 * t;
    if (h) *h = H + t * (c0 + 0.5 * c1 * t);
    if (s) *s = S + (c0 - c1 * Tk) * log(T / Tk) + c1 * t;
}

edl_medium *edl_medium_create(const edl_species_data *d, edl_medium_kind kind, edl_log *lg) {
    edl_medium *m;
    int i, j, k;
    if (!d) {
        edl_logf(lg, EDL_LOG_ERROR, "edl_medium_create: no species data");
        return NULL;
    }
    if (kind != EDL_MEDIUM_NASA7 && kind != EDL_MEDIUM_LINEAR_CP) {
        edl_logf(lg, EDL_LOG_ERROR, "%s: unknown medium kind %d", d->path, (int)kind);
        return NULL;
    }
    m = calloc(1, sizeof *m);
    if (!m) {
        edl_logf(lg, EDL_LOG_ERROR, "%s: out of memory", d->path);
        return NULL;
    }
    m->kind = kind;
    for (i = 0; i < EDL_NMAIN; i++) {
        int idx = edl_species_index(d, edl_species_symbol[i]);
        if (idx < 0 && i == EDL_SP_AR) idx = edl_species_index(d, "AR"); /* Cantera's name */
        if (idx < 0) {
            edl_logf(lg, EDL_LOG_ERROR, "%s: species '%s' missing (needed by the gas medium)",
                     d->path, edl_species_symbol[i]);
            free(m);
            return NULL;
        }
        m->sp[i] = d->sp[idx];
        m->inv_M[i] = 1.0 / m->sp[i].M;
    }
    /* Distinct T_mid values, ascending: h(T) jumps slightly at each of them
     * (the two NASA sets do not join exactly), see edl_medium_T_from_h. */
    for (i = 0; i < EDL_NMAIN; i++) {
        double t = m->sp[i].T_mid;
        for (j = 0; j < m->ntmid && m->tmid[j] < t; j++) {}
        if (j < m->ntmid && m->tmid[j] == t) continue;
        memmove(&m->tmid[j + 1], &m->tmid[j], (size_t)(m->ntmid - j) * sizeof m->tmid[0]);
        m->tmid[j] = t;
        m->ntmid++;
    }
    for (j = 0; j <= m->ntmid; j++)
        for (i = 0; i < EDL_NMAIN; i++) {
            const nasa_species *s = &m->sp[i];
            const double *a = j == m->ntmid || s->T_mid < m->tmid[j] ? s->hi : s->lo;
            for (k = 0; k < 7; k++) m->pa[j][i][k] = s->R * a[k];
        }
    /* LINEAR_CP tables. */
    for (i = 0; i < EDL_NMAIN; i++) {
        const nasa_species *s = &m->sp[i];
        int kr = (int)((T_REF - LIN_T0) / LIN_DT); /* segment holding 298.15 K */
        double Tk, t;
        for (k = 0; k < LIN_N; k++) {
            double T = LIN_T0 + k * LIN_DT;
            m->cp[i][k] = s->R * nasa_cp_R(nasa_coef(s, T), T);
            if (!(m->cp[i][k] > 0)) {
                edl_logf(lg, EDL_LOG_ERROR, "%s: species '%s': cp %g <= 0 at %g K", d->path,
                         s->name, m->cp[i][k], T);
                free(m);
                return NULL;
            }
        }
        for (k = 0; k < LIN_N - 1; k++) m->sl[i][k] = (m->cp[i][k + 1] - m->cp[i][k]) / LIN_DT;
        m->sl[i][LIN_N - 1] = 0.0;
        /* anchor: node kr from the NASA h, s at 298.15 K minus the integral
         * of the segment's linear cp from T_k to 298.15 K */
        Tk = LIN_T0 + kr * LIN_DT;
        t = T_REF - Tk;
        m->h[i][kr] = s->R * nasa_h_R(nasa_coef(s, T_REF), T_REF) -
                      t * (m->cp[i][kr] + 0.5 * m->sl[i][kr] * t);
        m->s[i][kr] = s->R * nasa_s_R(nasa_coef(s, T_REF), T_REF) -
                      ((m->cp[i][kr] - m->sl[i][kr] * Tk) * log(T_REF / Tk) + m->sl[i][kr] * t);
        for (k = kr; k < LIN_N - 1; k++) { /* upwards: trapezoid, exact for linear cp */
            double a = LIN_T0 + k * LIN_DT, b = a + LIN_DT;
            m->h[i][k + 1] = m->h[i][k] + 0.5 * LIN_DT * (m->cp[i][k] + m->cp[i][k + 1]);
            m->s[i][k + 1] = m->s[i][k] + (m->cp[i][k] - m->sl[i][k] * a) * log(b / a) +
                             m->sl[i][k] * LIN_DT;
        }
        for (k = kr; k > 0; k--) { /* downwards */
            double a = LIN_T0 + (k - 1) * LIN_DT, b = a + LIN_DT;
            m->h[i][k - 1] = m->h[i][k] - 0.5 * LIN_DT * (m->cp[i][k - 1] + m->cp[i][k]);
            m->s[i][k - 1] = m->s[i][k] - ((m->cp[i][k - 1] - m->sl[i][k - 1] * a) * log(b / a) +
                                           m->sl[i][k - 1] * LIN_DT);
        }
    }
    return m;
}

void edl_medium_free(edl_medium *m) { free(m); }

edl_medium_kind edl_medium_kind_of(const edl_medium *m) { return m->kind; }

double edl_medium_R(const edl_medium *m, const double *X) {
    double Y[EDL_NMAIN];
    main_fractions(X, Y);
    return mix_R(m, Y);
}

double edl_medium_cp(const edl_medium *m, double T, const double *X) {
    double Y[EDL_NMAIN], cp;
    main_fractions(X, Y);
    if (m->kind == EDL_MEDIUM_LINEAR_CP) lin_mix(m, Y, T, NULL, &cp, NULL);
    else nasa_mix(m, Y, T, NULL, &cp);
    return cp;
}

double edl_medium_h(const edl_medium *m, double T, const double *X) {
    double Y[EDL_NMAIN], h;
    main_fractions(X, Y);
    if (m->kind == EDL_MEDIUM_LINEAR_CP) lin_mix(m, Y, T, &h, NULL, NULL);
    else nasa_mix(m, Y, T, &h, NULL);
    return h;
}

double edl_medium_s(const edl_medium *m, double T, double p, const double *X) {
    double Y[EDL_NMAIN], s0, R, n = 0.0, mix = 0.0;
    int i;
    main_fractions(X, Y);
    if (m->kind == EDL_MEDIUM_LINEAR_CP) lin_mix(m, Y, T, NULL, NULL, &s0);
    else s0 = nasa_mix_s(m, Y, T);
    for (i = 0; i < EDL_NMAIN; i++) n += Y[i] * m->inv_M[i]; /* kmol/kg = 1/M */
    R = EDL_R_UNIVERSAL * n;
    for (i = 0; i < EDL_NMAIN; i++) {
        double x = Y[i] * m->inv_M[i] / n; /* mole fraction */
        if (x > 0) mix += x * log(x);
    }
    /* s = sum Y_i s_i(T) - R ln(p/p0) - R sum x_i ln x_i */
    return s0 - R * log(p / EDL_P0) - R * mix;
}

static void lin_or_nasa_mix(const edl_medium *m, const double *Y, double T, double *h, double *cp) {
    if (m->kind == EDL_MEDIUM_LINEAR_CP) lin_mix(m, Y, T, h, cp, NULL);
    else nasa_mix(m, Y, T, h, cp);
}

void edl_medium_props(const edl_medium *m, double T, const double *X, edl_gas_props *out) {
    double Y[EDL_NMAIN];
    main_fractions(X, Y);
    lin_or_nasa_mix(m, Y, T, &out->h, &out->cp);
    out->R = mix_R(m, Y);
}

/* LINEAR_CP: locate the segment by the mixture h at the nodes (h increases
 * with T since cp > 0), then the quadratic.  The segment is guessed from
 * the straight line between the end nodes' e (cp varies by a third over the
 * grid, so the guess is a few nodes off) and walked to the segment holding
 * e: the one bisection over the nodes finds, with about 5 node sums where
 * bisection took 8 (truck13l, linear cp, first 600 s of the WHTC). */
/* T with h(T) - Rs T = e (Rs = 0: T from h; Rs = R: T from u = h - R T);
 * cp - Rs > 0, so e(T) is increasing. */
static double lin_T_from_e(const edl_medium *m, double e, const double *Y, double Rs) {
    const double Tmax = LIN_T0 + (LIN_N - 1) * LIN_DT;
    double E, c0 = 0.0, c1 = 0.0, d, disc;
    int lo = 0, hi = LIN_N - 1, i;
#define NODE_E(k) (lin_node_h(m, Y, k) - Rs * (LIN_T0 + (k) * LIN_DT))
    E = NODE_E(0);
    if (!(e >= E)) { /* below the grid: constant cp (NaN e falls here) */
        for (i = 0; i < EDL_NMAIN; i++) c0 += Y[i] * m->cp[i][0];
        return LIN_T0 + (e - E) / (c0 - Rs);
    }
    double E_top = NODE_E(LIN_N - 1);
    if (e >= E_top) { /* above the grid: constant cp */
        for (i = 0; i < EDL_NMAIN; i++) c0 += Y[i] * m->cp[i][LIN_N - 1];
        return Tmax + (e - E_top) / (c0 - Rs);
    }
    /* E <= e < E_top: the guess lies in [0, LIN_N - 2]; then lo with
     * e(node lo) <= e < e(node lo + 1) */
    lo = (int)((e - E) / (E_top - E) * (LIN_N - 1));
    if (lo > LIN_N - 2) lo = LIN_N - 2;
    while (lo > 0 && NODE_E(lo) > e) lo--; /* (e convex in T where cp rises, as for the shipped species: the guess is at or below) */
    while (lo < hi - 1 && NODE_E(lo + 1) <= e) lo++;
    for (i = 0; i < EDL_NMAIN; i++) {
        c0 += Y[i] * m->cp[i][lo];
        c1 += Y[i] * m->sl[i][lo];
    }
    c0 -= Rs;
    d = e - NODE_E(lo);
#undef NODE_E
    /* c1/2 t^2 + c0 t - d = 0; c0^2 + 2 c1 d = (cp(T) - Rs)^2 >= 0 on the segment */
    disc = c0 * c0 + 2.0 * c1 * d;
    if (disc < 0) disc = 0;
    return LIN_T0 + lo * LIN_DT + 2.0 * d / (c0 + sqrt(disc));
}

/*
 * NASA7: Halley's iteration on f = h(T) - h, safeguarded by bisection.  The
 * two NASA sets of a species do not join exactly at T_mid, so h(T) has tiny
 * jumps there (N2: -0.19 J/kg at 1000 K) and some h have two solutions
 * within ~2e-4 K.  Following the "T_mid uses the low set" convention, the
 * solution is sought on the lowest piece (between consecutive T_mid) whose
 * top reaches h, so that T_from_h(h(T_mid)) = T_mid.  Inside a piece h is a
 * polynomial, f' = cp and f'' = dcp/dT, and the step is
 *   dT = -2 f f' / (2 f'^2 - f f'')
 * (Newton's -f/f' where that would more than double it).  The error left by
 * a step is about K dT^3 with K T^2 <= 0.16 for these media (150..3500 K, T
 * from h and from u), so a step |dT| <= HALLEY_RTOL T leaves <= 1.6e-16 T,
 * below the rounding of f, and is the last: converged to rounding as Newton
 * to NEWTON_RTOL was (3.8e-15 at worst against bisection to adjacent
 * doubles).  The fast truck's first 600 s: 2.0 evaluations a T from h (3.1
 * with Newton), 2.4 a T from u (3.9; the volumes' guess is their initial
 * T).  The same for u = h - R T (T from u, cv = cp - R > 0).
 */
/* T with h(T) - Rs T = e (Rs = 0: T from h; Rs = R: T from u = h - R T);
 * c: the mixture polynomial of the piece the iterates stayed on. */
static double nasa_T_from_e(const edl_medium *m, double e, const double *Y, double T, double Rs, double c[7]) {
    double lo = 0.0, hi = HUGE_VAL; /* bracket: e(lo) < e <= e(hi) */
    int hi_known = 0, j, it;
    for (j = 0; j < m->ntmid; j++) { /* the lowest piece whose top reaches e */
        mix_coef(m, Y, j, 6, c);
        if (e <= nasa_h_R(c, m->tmid[j]) - Rs * m->tmid[j]) { /* nasa_mix's h at tmid[j] */
            hi = m->tmid[j];
            break;
        }
        lo = m->tmid[j];
    }
    if (j == m->ntmid) mix_coef(m, Y, j, 6, c); /* the iterates stay in (lo, hi]: one piece */
    if (!(T > lo && T <= hi)) T = hi < HUGE_VAL ? (lo > 0 ? 0.5 * (lo + hi) : hi) : 1.25 * lo;
    /* f = h - Rs T - e with e in the constant term (the spread of T over
     * guesses 7e-15 -> 5e-16), cp = f' = cp - Rs, g = f'' = dcp/dT */
    const double b0 = c[5] - e, b1 = c[0] - Rs, b2 = c[1] * 0.5, b3 = c[2] * THIRD, b4 = c[3] * 0.25, b5 = c[4] * FIFTH;
    const double g2 = 2.0 * c[2], g3 = 3.0 * c[3], g4 = 4.0 * c[4];
    for (it = 0; it < NEWTON_MAXIT; it++) {
        double f = b0 + T * (b1 + T * (b2 + T * (b3 + T * (b4 + T * b5))));
        double cp = b1 + T * (c[1] + T * (c[2] + T * (c[3] + T * c[4])));
        double g = c[1] + T * (g2 + T * (g3 + T * g4)), den = 2.0 * cp * cp - f * g, dT, Tn;
        if (f == 0) return T;
        if (f > 0) {
            hi = T;
            hi_known = 1;
        } else {
            lo = T;
        }
        dT = den > cp * cp ? -2.0 * f * cp / den : -f / cp;
        if (cp > 0 && fabs(dT) <= HALLEY_RTOL * T) return T + dT;
        Tn = T + dT;
        if (!(cp > 0) || !(Tn > lo && Tn < hi)) {
            if (hi < HUGE_VAL && !hi_known && Tn >= hi) Tn = hi; /* try the piece's top */
            else if (hi < HUGE_VAL && lo > 0) Tn = 0.5 * (lo + hi);
            else if (hi < HUGE_VAL) Tn = 0.5 * hi;
            else Tn = 2.0 * lo;
            if (fabs(Tn - T) <= NEWTON_RTOL * T || hi - lo <= NEWTON_RTOL * hi) return Tn;
        }
        T = Tn;
    }
    return T;
}

double edl_medium_T_from_h(const edl_medium *m, double h, const double *X, double T_guess) {
    double Y[EDL_NMAIN], c[7];
    main_fractions(X, Y);
    if (!(h == h) || !(Y[0] == Y[0])) return NAN; /* NaN h, or no main species */
    if (m->kind == EDL_MEDIUM_LINEAR_CP) return lin_T_from_e(m, h, Y, 0.0);
    return nasa_T_from_e(m, h, Y, T_guess > 0 ? T_guess : 600.0, 0.0, c);
}

double edl__medium_T_from_u_props(const edl_medium *m, double u, const double *X, double T_guess,
                                  edl_gas_props *props) {
    double Y[EDL_NMAIN], c[7], T;
    main_fractions(X, Y);
    double R = mix_R(m, Y);
    if (!(u == u) || !(Y[0] == Y[0])) T = NAN;
    else if (m->kind == EDL_MEDIUM_LINEAR_CP) T = lin_T_from_e(m, u, Y, R);
    else T = nasa_T_from_e(m, u, Y, T_guess > 0 ? T_guess : 600.0, R, c);
    if (props) {
        if (m->kind == EDL_MEDIUM_LINEAR_CP || !(T == T)) {
            lin_or_nasa_mix(m, Y, T, &props->h, &props->cp);
        } else { /* the polynomial T was solved on: h - R T = u there */
            props->h = nasa_h_R(c, T);
            props->cp = nasa_cp_R(c, T);
        }
        props->R = R;
    }
    return T;
}

double edl_medium_T_from_u(const edl_medium *m, double u, const double *X, double T_guess) {
    return edl__medium_T_from_u_props(m, u, X, T_guess, NULL);
}

/*
 * Isentropic end temperature at fixed composition: s0(T) = s0(T_1) + g, g =
 * R ln pi (s = s0(T) - R ln(p/p0) - R sum x ln x; the mixing term cancels at
 * fixed X).
 * NASA7: in x = ln T on the mixture's polynomial of the iterate's piece
 * (made once per piece), where s0 = a0 x + P(T) + a6 is nearly linear:
 * ds0/dx = cp, d2s0/dx2 = T dcp/dT.  Halley's steps in x,
 *   dx = -2 f cp / (2 cp^2 - f T dcp/dT),  f = s0(x) - s0(x_1) - g,
 * the first from T_1 (f = -g; its Newton step is the constant-cp guess T_1
 * pi^(R/cp), off by ~1e-3 where this one is off by 1e-4..1e-7), each moving
 * T by exp(dx).  x - x_1 is the sum of the steps, so on T_1's piece f = a0
 * (x - x_1) + P(T) - P(T_1) - g takes no log (ln T_1 only on another piece).
 * The error left by a step is about K dx^3, |K| <= 0.09 for these media
 * (150..3500 K), so a step |dx| <= HALLEY_RTOL that stays on its piece is
 * the last, T e^dx by its cubic: 1.0e-15 at worst against a 40-digit
 * solution (Newton on s: 2.6e-15).  Where s0 jumps up over the target at a
 * T_mid (the sets do not join: air by 4e-4 J/(kg K) at 1000 K, a 5e-4 K
 * window) the steps cross it back and forth: that T_mid, the least T with
 * s0 >= target (Newton ended there in NaN).  The fast truck's first 600 s:
 * 1.3 evaluations after T_1's, one log and 1.3 exp a call (2.9, 4.9 logs and
 * a pow with Newton in T); 997 -> 585 instructions a call.
 * LINEAR_CP (cp kinks at the nodes): Newton in T to NEWTON_RTOL from T_1
 * pi^(R/cp(T_1)).
 */
/* f = s0(T) - s0(T_1) - g on coefficients a, X = ln T - x_1 (a1: T_1's) */
static double isen_f(const double *a, const double *a1, double T, double X, double x_1, double P1, double g) {
    double f = a[0] * X + nasa_s_poly_R(a, T) - P1 - g;
    return a == a1 ? f : f + (a[0] - a1[0]) * x_1;
}

static double nasa_T_isentropic(const edl_medium *m, const double *Y, double T_1, double g, double c[][7], int *jr) {
    int made[EDL_NMAIN + 1] = {0}, j1 = nasa_piece(m, T_1), j, jp = -1;
    mix_coef(m, Y, j1, 7, c[j1]);
    made[j1] = 1;
    const double *a = c[j1];
    double cp = nasa_cp_R(a, T_1), dcp = nasa_dcp_R(a, T_1);
    double P1 = nasa_s_poly_R(a, T_1); /* s0(T_1) - a0 x_1 */
    double den = 2.0 * cp * cp + g * T_1 * dcp, x_1 = NAN;
    double X = den > cp * cp ? 2.0 * g * cp / den : g / cp, T = T_1 * exp(X); /* X = x - x_1 */
    j = nasa_piece(m, T);
    for (int it = 0; it < 50; it++) {
        if (!(made[j])) {
            mix_coef(m, Y, j, 7, c[j]);
            made[j] = 1;
        }
        a = c[j];
        if (j != j1 && x_1 != x_1) x_1 = log(T_1);
        double f = isen_f(a, c[j1], T, X, x_1, P1, g), dx, Tn;
        cp = nasa_cp_R(a, T);
        dcp = nasa_dcp_R(a, T);
        den = 2.0 * cp * cp - f * T * dcp;
        dx = den > cp * cp ? -2.0 * f * cp / den : -f / cp;
        int jn;
        if (fabs(dx) <= HALLEY_RTOL) {
            Tn = T + T * (dx * (1.0 + dx * (0.5 + dx / 6.0)));
            if ((jn = nasa_piece(m, Tn)) == j) {
                *jr = j;
                return Tn;
            }
        } else {
            if (dx < -0.69) dx = -0.69; /* at most halves T */
            Tn = T * exp(dx);
            jn = nasa_piece(m, Tn);
        }
        X += dx;
        if (jn != j && jn == jp && abs(jn - j) == 1) { /* back across the T_mid b the last step crossed */
            int l = j < jn ? j : jn;
            double b = m->tmid[l], Xb = log(b / T_1);
            if (x_1 != x_1) x_1 = log(T_1);
            double tol = 1e-14 * cp; /* the rounding of f: b is the root to 1e-14 */
            if (isen_f(c[l], c[j1], b, Xb, x_1, P1, g) <= tol && isen_f(c[l + 1], c[j1], b, Xb, x_1, P1, g) >= -tol) {
                *jr = l; /* s0 jumps over the target at b (the sets do not join): the least T above it */
                return b;
            }
        }
        if (jn != j) jp = j;
        T = Tn;
        j = jn;
    }
    return NAN;
}

static double lin_T_isentropic(const edl_medium *m, const double *Y, double T_1, double g) {
    double s0, cp;
    lin_mix(m, Y, T_1, NULL, &cp, &s0);
    double s_target = s0 + g, T = T_1 * exp(g / cp);
    for (int it = 0; it < 50; it++) {
        lin_mix(m, Y, T, NULL, &cp, &s0);
        double dT = -(s0 - s_target) * T / cp;
        if (fabs(dT) <= NEWTON_RTOL * T) return T + dT;
        T = T + dT > 0.5 * T ? T + dT : 0.5 * T; /* stays positive */
    }
    return NAN;
}

double edl_medium_T_isentropic(const edl_medium *m, double T_1, double pi, const double *X, edl_gas_props *props) {
    double Y[EDL_NMAIN], c[EDL_NMAIN + 1][7], T;
    int j = 0;
    main_fractions(X, Y);
    if (!(T_1 > 0) || !(pi > 0) || !(Y[0] == Y[0])) return NAN;
    double R = mix_R(m, Y), g = R * log(pi);
    if (m->kind == EDL_MEDIUM_LINEAR_CP) T = lin_T_isentropic(m, Y, T_1, g);
    else T = nasa_T_isentropic(m, Y, T_1, g, c, &j);
    if (props && T == T) {
        if (m->kind == EDL_MEDIUM_LINEAR_CP) {
            lin_mix(m, Y, T, &props->h, &props->cp, NULL);
        } else { /* T is on piece j: nasa_mix's polynomial */
            props->h = nasa_h_R(c[j], T);
            props->cp = nasa_cp_R(c[j], T);
        }
        props->R = R;
    }
    return T;
}

/* ---- presets ----------------------------------------------------------------------- */

void edl_mole_to_mass(const double *y, double *X) {
    double sum = 0.0;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) sum += y[i] * edl_main_molar_mass[i];
    for (i = 0; i < EDL_NMAIN; i++) X[i] = sum > 0 ? y[i] * edl_main_molar_mass[i] / sum : 0.0;
    for (i = EDL_NMAIN; i < EDL_NSPECIES; i++) X[i] = 0.0;
}

/* Dry air by mole (the composition used throughout EDL). */
static const double air_mole[EDL_NMAIN] = {0.7808, 0.2095, 0.0004, 0.0, 0.0093};

void edl_preset_air(double *X) { edl_mole_to_mass(air_mole, X); }

/* Complete combustion per mol C:  CH_y + lambda (1 + y/4) O2 + air N2/Ar/CO2
 *   -> (1 + n_CO2,air) CO2 + y/2 H2O + (lambda - 1)(1 + y/4) O2 + N2 + Ar.
 * lambda < 1 is treated as 1 (no CO/H2 chemistry here), y < 0 as 0. */
void edl_preset_exhaust(double lambda, double y_HC, double *X) {
    double y = y_HC > 0 ? y_HC : 0.0;
    double lam = lambda > 1 ? lambda : 1.0;
    double o2_st = 1.0 + y / 4.0;                  /* O2 needed per mol C */
    double n_air = lam * o2_st / air_mole[EDL_SP_O2]; /* mol air per mol C */
    double n[EDL_NMAIN];
    n[EDL_SP_N2] = air_mole[EDL_SP_N2] * n_air;
    n[EDL_SP_O2] = (lam - 1.0) * o2_st;
    n[EDL_SP_CO2] = 1.0 + air_mole[EDL_SP_CO2] * n_air;
    n[EDL_SP_H2O] = y / 2.0;
    n[EDL_SP_AR] = air_mole[EDL_SP_AR] * n_air;
    edl_mole_to_mass(n, X);
}
