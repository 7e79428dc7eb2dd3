/* tests/c/test_media.c — NASA7 species data and the gas media (edl/media.h)
 * against Cantera's values in data/thermo/reference_points.csv, the
 * LINEAR_CP medium against NASA7, T_from_h round trips, trace species,
 * presets, and load errors.  Run from the repository root. */
#include "check.h"

#include <unistd.h>

#include "edl/media.h"

/* libedl internal (internal.h): the host's gas_T_from_u */
double edl__medium_T_from_u_props(const edl_medium *m, double u, const double *X, double T_guess,
                                  edl_gas_props *props);

#define NASA7_PATH TEST_DATA("thermo/nasa7.csv")
#define REF_PATH TEST_DATA("thermo/reference_points.csv")

/* ---- log capture --------------------------------------------------------- */
static char last_msg[4096];
static int nmsg;
static void capture(void *user, edl_log_level level, const char *msg) {
    (void)user;
    if (level == EDL_LOG_ERROR) {
        snprintf(last_msg, sizeof last_msg, "%s", msg);
        nmsg++;
    }
}
static edl_log cap_log = {capture, NULL, 0};
static void cap_reset(void) {
    last_msg[0] = '\0';
    nmsg = 0;
    cap_log.nerrors = 0;
}

static double maxd(double a, double b) { return a > b ? a : b; }
static double rel_err(double a, double b, double floor_) {
    return fabs(a - b) / maxd(fabs(b), floor_);
}

/* ---- reference file (text species column: read here with stdio) ---------- */
#define MAXREF 256
typedef struct {
    char name[64];
    double T, cp, h, s;
} ref_row;
static ref_row refs[MAXREF];
static int nref;
static char ref_comment[8192];

static int read_refs(void) {
    char line[8192];
    int header = 0, lineno = 0;
    FILE *f = fopen(REF_PATH, "r");
    if (!f) return -1;
    while (fgets(line, sizeof line, f)) {
        char *p = line;
        lineno++;
        if (!strchr(line, '\n') && !feof(f)) {
            fprintf(stderr, "%s:%d: line too long for the test\n", REF_PATH, lineno);
            fclose(f);
            return -1;
        }
        if (*p == '#') {
            if (!ref_comment[0]) snprintf(ref_comment, sizeof ref_comment, "%s", p + 1);
            continue;
        }
        if (strspn(p, " \t\r\n") == strlen(p)) continue;
        if (!header) { /* species,T_K,cp_J_per_kg_K,h_J_per_kg,s_J_per_kg_K */
            header = 1;
            continue;
        }
        if (nref >= MAXREF) break;
        {
            ref_row *r = &refs[nref];
            char *tok = strtok(p, ",");
            int n = 0;
            if (tok) snprintf(r->name, sizeof r->name, "%s", tok);
            while ((tok = strtok(NULL, ",\r\n")) && n < 4) {
                double v = strtod(tok, NULL);
                if (n == 0) r->T = v;
                else if (n == 1) r->cp = v;
                else if (n == 2) r->h = v;
                else r->s = v;
                n++;
            }
            if (n != 4) {
                fprintf(stderr, "%s:%d: expected 5 cells\n", REF_PATH, lineno);
                fclose(f);
                return -1;
            }
            nref++;
        }
    }
    fclose(f);
    return 0;
}

/* Mole fractions "X: N2=... O2=... (M=..." of mixture `key` in the comment. */
static int parse_mix(const char *key, double *y, double *M) {
    const char *p = strstr(ref_comment, key);
    int i, n = 0;
    for (i = 0; i < EDL_NMAIN; i++) y[i] = 0.0;
    *M = 0.0;
    if (!p || !(p = strstr(p, "X:"))) return -1;
    p += 2;
    for (;;) {
        char sp[16];
        double v;
        int used = 0;
        while (*p == ' ') p++;
        if (sscanf(p, "%15[A-Za-z0-9]=%lf%n", sp, &v, &used) != 2) break;
        for (i = 0; i < EDL_NMAIN; i++)
            if (strcmp(sp, edl_species_symbol[i]) == 0) {
                y[i] = v;
                n++;
            }
        p += used;
    }
    if (!(p = strstr(p, "M="))) return -1;
    *M = strtod(p + 2, NULL);
    return n;
}

/* ---- tests ------------------------------------------------------------------ */
static void test_log(void) {
    edl_log lg = {NULL, NULL, 0};
    edl_logf(NULL, EDL_LOG_ERROR, "dropped %d", 1); /* must not crash */
    edl_logf(&lg, EDL_LOG_ERROR, "no handler");
    edl_logf(&lg, EDL_LOG_WARNING, "no handler");
    CHECK(lg.nerrors == 1, "nerrors %d", lg.nerrors);
    cap_reset();
    edl_logf(&cap_log, EDL_LOG_ERROR, "%s:%d: x=%g", "f.csv", 7, 2.5);
    CHECK(strcmp(last_msg, "f.csv:7: x=2.5") == 0, "message '%s'", last_msg);
    CHECK(cap_log.nerrors == 1, "nerrors %d", cap_log.nerrors);
}

static void test_species(const edl_species_data *d) {
    int i;
    CHECK(edl_species_count(d) == 10, "species count %d", edl_species_count(d));
    CHECK(edl_species_index(d, "nC12H26") >= 0, "nC12H26 missing");
    CHECK(edl_species_index(d, "XYZ") == -1, "XYZ found");
    CHECK(edl_species_name(d, 0) && strcmp(edl_species_name(d, 0), "N2") == 0, "first name");
    CHECK(edl_species_name(d, 99) == NULL, "out of range name");
    for (i = 0; i < EDL_NMAIN; i++) {
        int k = edl_species_index(d, edl_species_symbol[i]);
        CHECK(k >= 0, "species %s missing", edl_species_symbol[i]);
        if (k >= 0) CHECK_REL(edl_species_molar_mass(d, k), edl_main_molar_mass[i], 1e-12, 0.0);
    }
    CHECK(strcmp(edl_species_symbol[EDL_SP_SOOT], "soot") == 0 &&
              strcmp(edl_species_symbol[EDL_SP_CO], "CO") == 0,
          "symbols");
}

/* Every reference row: pure species by the NASA7 data, mixtures by the
 * NASA7 medium at p0.  1e-9 relative; h relative to max(|h|, 1e3 J/kg):
 * the absolute h crosses zero (e.g. Ar at 300 K is 963 J/kg), where a pure
 * relative measure is meaningless. */
static void test_reference(const edl_species_data *d, const edl_medium *m, const double *Xair,
                           const double *Xexh) {
    double e_cp = 0, e_h = 0, e_s = 0, em_cp = 0, em_h = 0, em_s = 0;
    int r, nmix = 0, npure = 0;
    for (r = 0; r < nref; r++) {
        const ref_row *q = &refs[r];
        double cp, h, s;
        int mix = 0;
        if (strcmp(q->name, "air") == 0 || strcmp(q->name, "exhaust_lambda1.5") == 0) {
            const double *X = q->name[0] == 'a' ? Xair : Xexh;
            cp = edl_medium_cp(m, q->T, X);
            h = edl_medium_h(m, q->T, X);
            s = edl_medium_s(m, q->T, EDL_P0, X);
            mix = 1;
            nmix++;
        } else {
            int k = edl_species_index(d, q->name);
            CHECK(k >= 0, "reference species %s not in nasa7.csv", q->name);
            if (k < 0) continue;
            cp = edl_species_cp(d, k, q->T);
            h = edl_species_h(d, k, q->T);
            s = edl_species_s(d, k, q->T);
            npure++;
        }
        CHECK(rel_err(cp, q->cp, 0) <= 1e-9, "%s %g K: cp %.12g vs %.12g", q->name, q->T, cp, q->cp);
        CHECK(rel_err(h, q->h, 1e3) <= 1e-9, "%s %g K: h %.12g vs %.12g", q->name, q->T, h, q->h);
        CHECK(rel_err(s, q->s, 0) <= 1e-9, "%s %g K: s %.12g vs %.12g", q->name, q->T, s, q->s);
        if (mix) {
            em_cp = maxd(em_cp, rel_err(cp, q->cp, 0));
            em_h = maxd(em_h, rel_err(h, q->h, 1e3));
            em_s = maxd(em_s, rel_err(s, q->s, 0));
        } else {
            e_cp = maxd(e_cp, rel_err(cp, q->cp, 0));
            e_h = maxd(e_h, rel_err(h, q->h, 1e3));
            e_s = maxd(e_s, rel_err(s, q->s, 0));
        }
    }
    CHECK(nref == 96 && npure == 80 && nmix == 16, "reference rows %d (pure %d, mixtures %d)", nref,
          npure, nmix);
    printf("info: NASA7 vs Cantera, max rel error: species cp %.2e h %.2e s %.2e; "
           "mixtures cp %.2e h %.2e s %.2e\n",
           e_cp, e_h, e_s, em_cp, em_h, em_s);
}

static void test_presets(const edl_medium *m, double *Xair, double *Xexh) {
    double y[EDL_NMAIN], M, X[EDL_NSPECIES], sum = 0;
    int i;
    /* air: the preset against the composition stated in the reference */
    CHECK(parse_mix("air X:", y, &M) == 4, "air composition not found in the reference header");
    edl_preset_air(Xair);
    edl_mole_to_mass(y, X);
    for (i = 0; i < EDL_NSPECIES; i++) CHECK_REL(Xair[i], X[i], 1e-12, 1e-15);
    CHECK_REL(edl_medium_R(m, Xair), EDL_R_UNIVERSAL / M, 1e-12, 0.0);
    /* exhaust at lambda 1.5 of CH1.8 */
    CHECK(parse_mix("exhaust_lambda1.5 =", y, &M) == 5, "exhaust composition not found");
    edl_mole_to_mass(y, Xexh);
    edl_preset_exhaust(1.5, 1.8, X);
    for (i = 0; i < EDL_NSPECIES; i++) {
        CHECK_REL(X[i], Xexh[i], 1e-9, 1e-12);
        sum += X[i];
    }
    CHECK_REL(sum, 1.0, 1e-14, 0.0);
    CHECK_REL(edl_medium_R(m, Xexh), EDL_R_UNIVERSAL / M, 1e-12, 0.0);
    /* lambda = 1: no O2 left */
    edl_preset_exhaust(1.0, 1.8, X);
    CHECK(X[EDL_SP_O2] == 0.0 && X[EDL_SP_H2O] > 0, "stoichiometric O2 %g", X[EDL_SP_O2]);
}

static void test_entropy_pressure(const edl_medium *m, const double *X) {
    double R = edl_medium_R(m, X);
    double s1 = edl_medium_s(m, 700.0, EDL_P0, X), s2 = edl_medium_s(m, 700.0, 2 * EDL_P0, X);
    CHECK_REL(s2, s1 - R * log(2.0), 1e-13, 0.0);
}

/* LINEAR_CP vs NASA7 over 250..1100 K: cp within 0.5 %; h(T) - h(298.15)
 * within 0.5 % of NASA's, measured against max(|dh|, cp * 10 K): dh -> 0 at
 * 298.15 K, where a relative error is meaningless; the floor is the enthalpy
 * of a 10 K temperature change (i.e. a 0.05 K temperature error at most). */
static void test_linear_accuracy(const edl_medium *nasa, const edl_medium *lin, const double *X,
                                 const char *what) {
    double e_cp = 0, e_dh = 0, T;
    double h0n = edl_medium_h(nasa, 298.15, X), h0l = edl_medium_h(lin, 298.15, X);
    CHECK_REL(h0l, h0n, 1e-13, 1e3);
    for (T = 250; T <= 1100; T += 1) {
        double cpn = edl_medium_cp(nasa, T, X), cpl = edl_medium_cp(lin, T, X);
        double dhn = edl_medium_h(nasa, T, X) - h0n, dhl = edl_medium_h(lin, T, X) - h0l;
        double ec = rel_err(cpl, cpn, 0), eh = rel_err(dhl, dhn, cpn * 10.0);
        CHECK(ec <= 5e-3, "%s %g K: linear cp %.8g vs %.8g", what, T, cpl, cpn);
        CHECK(eh <= 5e-3, "%s %g K: linear dh %.8g vs %.8g", what, T, dhl, dhn);
        e_cp = maxd(e_cp, ec);
        e_dh = maxd(e_dh, eh);
    }
    printf("info: LINEAR_CP %s 250..1100 K: max rel error cp %.2e, h-h298 %.2e\n", what, e_cp, e_dh);
}

static void test_T_from_h(const edl_medium *m, const double *X, const char *what) {
    double T, emax = 0;
    for (T = 250; T <= 2000; T += 1) {
        double h = edl_medium_h(m, T, X);
        double T1 = edl_medium_T_from_h(m, h, X, 0.0);
        double T2 = edl_medium_T_from_h(m, h, X, T + 300.0);
        double T3 = edl_medium_T_from_h(m, h, X, 2500.0);
        CHECK(rel_err(T1, T, 0) <= 1e-9, "%s: T_from_h(h(%g)) = %.15g", what, T, T1);
        CHECK(rel_err(T2, T, 0) <= 1e-9, "%s: T_from_h(h(%g), guess %g) = %.15g", what, T,
              T + 300.0, T2);
        CHECK(rel_err(T3, T, 0) <= 1e-9, "%s: T_from_h(h(%g), guess 2500) = %.15g", what, T, T3);
        emax = maxd(emax, maxd(rel_err(T1, T, 0), maxd(rel_err(T2, T, 0), rel_err(T3, T, 0))));
    }
    printf("info: %s T_from_h round trip 250..2000 K: max rel error %.2e\n", what, emax);
}

/* T from u = h - R T: the round trip, from far guesses too, and beyond the
 * LINEAR_CP grid and the NASA ranges' joints. */
static void test_T_from_u(const edl_medium *m, const double *X, const char *what) {
    double T, emax = 0, R = edl_medium_R(m, X);
    for (T = 150; T <= 3500; T += 0.7) {
        double u = edl_medium_h(m, T, X) - R * T;
        double T1 = edl_medium_T_from_u(m, u, X, 0.0), T2 = edl_medium_T_from_u(m, u, X, 3000.0);
        CHECK(rel_err(T1, T, 0) <= 1e-11 && rel_err(T2, T, 0) <= 1e-11, "%s: T_from_u(u(%g)) = %.15g / %.15g", what,
              T, T1, T2);
        emax = maxd(emax, maxd(rel_err(T1, T, 0), rel_err(T2, T, 0)));
    }
    CHECK(isnan(edl_medium_T_from_u(m, NAN, X, 0.0)), "%s: T_from_u(NaN) is NaN", what);
    printf("info: %s T_from_u round trip 150..3500 K: max rel error %.2e\n", what, emax);
}

/* The root of F(T) = h(T) - Rs T - e between lo and hi (F(lo) < 0 <= F(hi)) by
 * bisection to adjacent doubles, h by edl_medium_h: the reference of the
 * inversions, independent of their iteration. */
static double bisect_T_from_e(const edl_medium *m, const double *X, double e, double Rs, double lo, double hi) {
    for (;;) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        if (edl_medium_h(m, mid, X) - Rs * mid - e < 0) lo = mid;
        else hi = mid;
    }
    return fabs(edl_medium_h(m, lo, X) - Rs * lo - e) < fabs(edl_medium_h(m, hi, X) - Rs * hi - e) ? lo : hi;
}

/* The gases of the convergence tests below, as mass fractions: air, two
 * exhausts (lambda 1 and 3, y_HC 1.8) and one pure main
 * species (mole fractions y). */
static void four_gases(const double y[EDL_NMAIN], double Xs[4][EDL_NSPECIES]) {
    edl_preset_air(Xs[0]);
    edl_preset_exhaust(1.0, 1.8, Xs[1]);
    edl_preset_exhaust(3.0, 1.8, Xs[2]);
    edl_mole_to_mass(y, Xs[3]);
}

/* NASA7 T from h and from u converged to rounding, whatever the guess: against
 * bisection to adjacent doubles (a last step taken too early would show
 * here: the iteration stops on the size of its step), and the same T from
 * near and far guesses ("a function of (u, X) only"), 150..3500 K, on both
 * sides of T_mid, for air, exhausts and a pure species. */
static void test_T_from_e_converged(const edl_medium *m) {
    double Xs[4][EDL_NSPECIES], emax = 0.0, smax = 0.0;
    const double y_n2[EDL_NMAIN] = {1, 0, 0, 0, 0};
    four_gases(y_n2, Xs);
    for (int x = 0; x < 4; x++) {
        const double *X = Xs[x];
        double R = edl_medium_R(m, X);
        for (double T = 150.0; T <= 3500.0; T += 0.83) {
            if (fabs(T - 1000.0) < 0.01) continue; /* two solutions within 2e-4 K: test_T_mid */
            for (int w = 0; w < 2; w++) {
                const double Rs = w ? R : 0.0, e = edl_medium_h(m, T, X) - Rs * T;
                const double guesses[] = {0.0, 300.0, 900.0, 1500.0, 3000.0, T * 1.0001, T * (1 - 2e-6)};
                double lo = T < 1000.0 ? 0.8 * T : fmax(0.8 * T, 1000.0 + 1e-9);
                double Tb = bisect_T_from_e(m, X, e, Rs, lo, T < 1000.0 ? fmin(1.2 * T, 1000.0) : 1.2 * T), T0 = NAN;
                for (int g = 0; g < 7; g++) {
                    double Tn = w ? edl_medium_T_from_u(m, e, X, guesses[g]) : edl_medium_T_from_h(m, e, X, guesses[g]);
                    double er = rel_err(Tn, Tb, 0), sp = g ? rel_err(Tn, T0, 0) : 0.0;
                    if (!g) T0 = Tn;
                    CHECK(er <= 2e-14 && sp <= 2e-15, "NASA7 X%d: T_from_%s(%g K, guess %g) = %.17g, bisection %.17g, "
                          "guess 0: %.17g", x, w ? "u" : "h", T, guesses[g], Tn, Tb, T0);
                    emax = fmax(emax, er);
                    smax = fmax(smax, sp);
                }
            }
        }
    }
    printf("info: NASA7 T_from_h/u 150..3500 K: max rel error %.2e against bisection, %.2e between guesses\n", emax, smax);
}

/* The host's T(u) with the properties there (a volume's hot path): the same
 * T as edl_medium_T_from_u, and h, cp, R those of edl_medium_props at it
 * (NASA7: from the mixture polynomial T was solved on, so h - R T = u). */
static void test_T_from_u_props(const edl_medium *m, const double *X, const char *what) {
    double T, eh = 0, ecp = 0, R = edl_medium_R(m, X);
    for (T = 150; T <= 3500; T += 0.7) {
        double u = edl_medium_h(m, T, X) - R * T;
        edl_gas_props g, ref;
        double T1 = edl__medium_T_from_u_props(m, u, X, 0.0, &g);
        edl_medium_props(m, T1, X, &ref);
        /* h near 0 at the 298.15 K reference: relative to cp T */
        double dh = fabs(g.h - ref.h) / (ref.cp * T1), dcp = rel_err(g.cp, ref.cp, 0);
        CHECK(T1 == edl_medium_T_from_u(m, u, X, 0.0) && dh <= 1e-14 && dcp <= 1e-14 && g.R == ref.R,
              "%s: props at T(u(%g)): h off by %.2e cp T, cp by %.2e", what, T, dh, dcp);
        CHECK(fabs(g.h - g.R * T1 - u) <= 1e-13 * ref.cp * T1, "%s: h - R T = u at T(u(%g))", what, T);
        eh = maxd(eh, dh);
        ecp = maxd(ecp, dcp);
    }
    edl_gas_props g;
    CHECK(isnan(edl__medium_T_from_u_props(m, NAN, X, 0.0, &g)) && isnan(g.h), "%s: props at T_from_u(NaN) are NaN", what);
    printf("info: %s T_from_u props 150..3500 K: max h error %.2e cp T, cp %.2e\n", what, eh, ecp);
}

/* The two NASA sets of N2 do not join exactly at T_mid = 1000 K (h jumps by
 * -0.19 J/kg), so h(T) is not monotonic within ~1.6e-4 K above 1000 K; the
 * inversion must return T_mid for h(T_mid) (low set, Cantera's rule) and be
 * exact just outside that window. */
/* T_isentropic: s(T_is, p_2) = s(T_1, p_1) by edl_medium_s (with its mixing
 * and pressure terms), compressions and expansions, also across T_mid = 1000
 * K; between the constant-cp bounds T_1 pi^(R/cp(T_1)) and T_1 pi^(R/cp(T_is)). */
static void test_T_isentropic(const edl_medium *m, const double *X, const char *what) {
    const double T1s[] = {250.0, 300.0, 450.0, 900.0, 1100.0, 1500.0}, pis[] = {0.25, 0.6, 1.0, 1.7, 3.5};
    double emax = 0.0;
    for (int a = 0; a < 6; a++)
        for (int b = 0; b < 5; b++) {
            double T1 = T1s[a], pi = pis[b], p1 = 2.0e5;
            edl_gas_props g;
            double T = edl_medium_T_isentropic(m, T1, pi, X, &g);
            double ds = edl_medium_s(m, T, pi * p1, X) - edl_medium_s(m, T1, p1, X);
            double R = edl_medium_R(m, X), e1 = R / edl_medium_cp(m, T1, X), e2 = R / edl_medium_cp(m, T, X);
            double lo = fmin(T1 * pow(pi, e1), T1 * pow(pi, e2)), hi = fmax(T1 * pow(pi, e1), T1 * pow(pi, e2));
            emax = fmax(emax, fabs(ds));
            CHECK(fabs(ds) <= 1e-9 * edl_medium_cp(m, T, X) && T >= lo * (1 - 1e-12) && T <= hi * (1 + 1e-12),
                  "%s: T_isentropic(%g K, pi %g) = %.12g K (ds %.2e J/kg/K, bounds %.6g..%.6g)", what, T1, pi, T, ds,
                  lo, hi);
            CHECK(rel_err(g.h, edl_medium_h(m, T, X), 0) <= 1e-14 && rel_err(g.cp, edl_medium_cp(m, T, X), 0) <= 1e-14,
                  "%s: properties at T_isentropic", what);
        }
    CHECK(isnan(edl_medium_T_isentropic(m, 300.0, -1.0, X, NULL)) && isnan(edl_medium_T_isentropic(m, 0.0, 2.0, X, NULL)),
          "%s: T_isentropic of a non-positive pi or T_1 is NaN", what);
    printf("info: %s T_isentropic: max |s(T_is, p_2) - s(T_1, p_1)| %.2e J/(kg K)\n", what, emax);
}

/* NASA7 T_isentropic converged to rounding: against bisection to adjacent
 * doubles on s(T, p_2) - s(T_1, p_1) by edl_medium_s (species by species,
 * six logs: independent of the iteration on the mixture polynomial), four
 * compositions, T_1 200..2500 K, pi 0.05..15; end temperatures near T_mid =
 * 1000 K reached from either side (the iteration changes piece there); and
 * targets in the gap where air's s0 jumps up at T_mid (the sets do not
 * join: no T has that s0, the least T above it is T_mid). */
static void test_T_isentropic_converged(const edl_medium *m) {
    double Xs[4][EDL_NSPECIES], emax = 0.0;
    const double pis[] = {0.05, 0.2, 0.5, 0.9, 0.999, 1.0, 1.001, 1.1, 1.7, 2.6, 4.0, 15.0};
    const double y_o2[EDL_NMAIN] = {0, 1, 0, 0, 0};
    four_gases(y_o2, Xs);
    for (int x = 0; x < 4; x++) {
        const double *X = Xs[x], R = edl_medium_R(m, X), p1 = 1.5e5;
        for (double T1 = 200.0; T1 <= 2500.0; T1 += 23.3)
            for (int k = 0; k < 12; k++) {
                double T = edl_medium_T_isentropic(m, T1, pis[k], X, NULL), s1 = edl_medium_s(m, T1, p1, X);
                double lo = 0.98 * T, hi = 1.02 * T, p2 = pis[k] * p1;
                CHECK(edl_medium_s(m, lo, p2, X) < s1 && edl_medium_s(m, hi, p2, X) > s1, "X%d: T_isentropic(%g K, pi %g) = %g: "
                      "no bracket", x, T1, pis[k], T);
                for (;;) {
                    double mid = 0.5 * (lo + hi);
                    if (!(mid > lo && mid < hi)) break;
                    if (edl_medium_s(m, mid, p2, X) < s1) lo = mid;
                    else hi = mid;
                }
                double Tb = fabs(edl_medium_s(m, lo, p2, X) - s1) < fabs(edl_medium_s(m, hi, p2, X) - s1) ? lo : hi;
                CHECK(rel_err(T, Tb, 0) <= 3e-14, "NASA7 X%d: T_isentropic(%g K, pi %g) = %.17g, bisection %.17g", x, T1, pis[k],
                      T, Tb);
                emax = fmax(emax, rel_err(T, Tb, 0));
            }
        /* T_end near T_mid, from below and above, pi from s itself */
        const double dT[] = {-3.0, -0.1, -1e-3, -2e-5, 2e-5, 1e-3, 0.1, 3.0}, T1s[] = {400.0, 950.0, 1050.0, 2000.0};
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 8; b++) {
                double Te = 1000.0 + dT[b], pi = exp((edl_medium_s(m, Te, EDL_P0, X) - edl_medium_s(m, T1s[a], EDL_P0, X)) / R);
                double T = edl_medium_T_isentropic(m, T1s[a], pi, X, NULL);
                CHECK(rel_err(T, Te, 0) <= 3e-14, "NASA7 X%d: T_isentropic(%g K, pi %.17g) = %.17g, expected %.17g", x, T1s[a], pi,
                      T, Te);
            }
    }
    /* air: s0 jumps up by ~4e-4 J/(kg K) at T_mid; targets in the gap */
    const double *X = Xs[0], R = edl_medium_R(m, X);
    double sL = edl_medium_s(m, 1000.0, EDL_P0, X), sH = edl_medium_s(m, nextafter(1000.0, 2000.0), EDL_P0, X);
    CHECK(sH - sL > 1e-4, "air's s0 jump at T_mid %.3g J/(kg K) (the gap test needs one)", sH - sL);
    for (double w = 0.0; w <= 1.0; w += 0.125)
        for (int a = 0; a < 2; a++) {
            double T1 = a ? 1600.0 : 500.0, pi = exp((sL + w * (sH - sL) - edl_medium_s(m, T1, EDL_P0, X)) / R);
            edl_gas_props g;
            double T = edl_medium_T_isentropic(m, T1, pi, X, &g);
            CHECK(T == 1000.0 && g.h == edl_medium_h(m, 1000.0, X), "NASA7 air: T_isentropic(%g K) into the s0 gap at T_mid "
                  "(%.3f of it): %.17g", T1, w, T);
        }
    printf("info: NASA7 T_isentropic: max rel error %.2e against bisection on s(T, p, X)\n", emax);
}

static void test_T_mid(const edl_medium *m) {
    double X[EDL_NSPECIES] = {1, 0, 0, 0, 0, 0, 0, 0, 0};
    const double T[] = {1000.0, 999.9999, 999.99, 1000.001, 1000.01};
    size_t i;
    for (i = 0; i < sizeof T / sizeof T[0]; i++) {
        double h = edl_medium_h(m, T[i], X);
        CHECK_REL(edl_medium_T_from_h(m, h, X, 0), T[i], 1e-12, 0);
        CHECK_REL(edl_medium_T_from_h(m, h, X, 1500), T[i], 1e-12, 0);
        CHECK_REL(edl_medium_T_from_h(m, h, X, 1000.00005), T[i], 1e-12, 0);
    }
}

/* Trace species take the carrier's properties: X scaled down plus traces
 * gives the properties of X. */
static void test_traces(const edl_medium *m, const double *X, const char *what) {
    double Xt[EDL_NSPECIES], T;
    int i;
    for (i = 0; i < EDL_NMAIN; i++) Xt[i] = X[i] * (1.0 - 1.1e-4);
    Xt[EDL_SP_NOX] = 1e-4;
    Xt[EDL_SP_SOOT] = 1e-5;
    Xt[EDL_SP_HC] = 0.0;
    Xt[EDL_SP_CO] = 0.0;
    for (T = 250; T <= 2000; T += 250) {
        edl_gas_props a, b;
        double h;
        edl_medium_props(m, T, X, &a);
        edl_medium_props(m, T, Xt, &b);
        CHECK(rel_err(b.cp, a.cp, 0) <= 1e-13, "%s %g K: cp with traces %.15g vs %.15g", what, T,
              b.cp, a.cp);
        CHECK(rel_err(b.h, a.h, 1e3) <= 1e-13, "%s %g K: h with traces", what, T);
        CHECK(rel_err(b.R, a.R, 0) <= 1e-13, "%s: R with traces", what);
        CHECK(rel_err(edl_medium_s(m, T, 2e5, Xt), edl_medium_s(m, T, 2e5, X), 0) <= 1e-13,
              "%s %g K: s with traces", what, T);
        /* props agrees with the single-property calls */
        CHECK(a.cp == edl_medium_cp(m, T, X) && a.h == edl_medium_h(m, T, X) &&
                  a.R == edl_medium_R(m, X),
              "%s: props differ from cp/h/R", what);
        h = edl_medium_h(m, T, Xt);
        CHECK(rel_err(edl_medium_T_from_h(m, h, Xt, 0), T, 0) <= 1e-9, "%s: T_from_h traces", what);
    }
}

static void test_linear_s(const edl_medium *nasa, const edl_medium *lin, const double *X) {
    /* s of the linear model: exact at 298.15 K, close elsewhere, and
     * consistent with its own cp: ds/dT = cp/T (central difference). */
    double T = 640.0, dT = 1e-3;
    double ds = (edl_medium_s(lin, T + dT, EDL_P0, X) - edl_medium_s(lin, T - dT, EDL_P0, X)) / (2 * dT);
    CHECK_REL(edl_medium_s(lin, 298.15, EDL_P0, X), edl_medium_s(nasa, 298.15, EDL_P0, X), 1e-13, 0);
    CHECK_REL(edl_medium_s(lin, 900.0, EDL_P0, X), edl_medium_s(nasa, 900.0, EDL_P0, X), 1e-3, 0);
    CHECK_REL(ds, edl_medium_cp(lin, T, X) / T, 1e-6, 0);
}

static void write_file(const char *path, const char *text) {
    FILE *f = fopen(path, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

static void test_errors(const edl_species_data *d) {
    char path[256];
    edl_species_data *bad;
    static const char *hdr = "species,molar_mass_kg_per_kmol,T_low,T_mid,T_high,"
                             "a1_low,a2_low,a3_low,a4_low,a5_low,a6_low,a7_low,"
                             "a1_high,a2_high,a3_high,a4_high,a5_high,a6_high,a7_high\n";
    char text[2048];

    /* a non-numeric cell on line 3 */
    snprintf(path, sizeof path, "/tmp/edl_test_media_%ld_a.csv", (long)getpid());
    snprintf(text, sizeof text, "# broken\n%sN2,28.014,300,1000,abc,1,0,0,0,0,0,0,1,0,0,0,0,0,0\n", hdr);
    write_file(path, text);
    cap_reset();
    bad = edl_species_data_load(path, &cap_log);
    CHECK(bad == NULL, "broken file loaded");
    CHECK(cap_log.nerrors > 0, "no error counted");
    CHECK(strstr(last_msg, path) && strstr(last_msg, ":3:"), "message '%s'", last_msg);
    edl_species_data_free(bad);
    remove(path);

    /* T_mid below T_low on line 4 (checked by the loader itself) */
    snprintf(path, sizeof path, "/tmp/edl_test_media_%ld_b.csv", (long)getpid());
    snprintf(text, sizeof text,
             "# ok\n%sAr,39.95,300,1000,5000,2.5,0,0,0,0,-745.375,4.366,2.5,0,0,0,0,-745.375,4.366\n"
             "N2,28.014,300,200,5000,1,0,0,0,0,0,0,1,0,0,0,0,0,0\n",
             hdr);
    write_file(path, text);
    cap_reset();
    bad = edl_species_data_load(path, &cap_log);
    CHECK(bad == NULL, "T_mid < T_low accepted");
    CHECK(strstr(last_msg, path) && strstr(last_msg, ":4:") && strstr(last_msg, "N2"),
          "message '%s'", last_msg);
    edl_species_data_free(bad);

    /* a file without the main species: loads, but no medium from it */
    snprintf(text, sizeof text,
             "%sAr,39.95,300,1000,5000,2.5,0,0,0,0,-745.375,4.366,2.5,0,0,0,0,-745.375,4.366\n", hdr);
    write_file(path, text);
    cap_reset();
    bad = edl_species_data_load(path, &cap_log);
    CHECK(bad && edl_species_count(bad) == 1 && cap_log.nerrors == 0, "one-species file");
    if (bad) {
        edl_medium *m = edl_medium_create(bad, EDL_MEDIUM_NASA7, &cap_log);
        CHECK(m == NULL, "medium without N2 created");
        CHECK(strstr(last_msg, "N2") != NULL, "message '%s'", last_msg);
        edl_medium_free(m);
    }
    edl_species_data_free(bad);
    remove(path);

    /* missing file */
    cap_reset();
    bad = edl_species_data_load("/nonexistent/nasa7.csv", &cap_log);
    CHECK(bad == NULL && cap_log.nerrors == 1 && strstr(last_msg, "/nonexistent/nasa7.csv"),
          "missing file: '%s'", last_msg);
    (void)d;
}

int main(void) {
    edl_species_data *d;
    edl_medium *nasa = NULL, *lin = NULL;
    double Xair[EDL_NSPECIES], Xexh[EDL_NSPECIES];

    test_log();
    cap_reset();
    d = edl_species_data_load(NASA7_PATH, &cap_log);
    CHECK(d != NULL, "load %s: %s", NASA7_PATH, last_msg);
    CHECK(read_refs() == 0, "cannot read %s", REF_PATH);
    if (!d) return check_done();
    nasa = edl_medium_create(d, EDL_MEDIUM_NASA7, &cap_log);
    lin = edl_medium_create(d, EDL_MEDIUM_LINEAR_CP, &cap_log);
    CHECK(nasa && lin, "medium create: %s", last_msg);
    if (!nasa || !lin) return check_done();
    edl_species_data_free(d); /* the media hold copies */
    d = edl_species_data_load(NASA7_PATH, &cap_log);
    CHECK(edl_medium_kind_of(nasa) == EDL_MEDIUM_NASA7 &&
              edl_medium_kind_of(lin) == EDL_MEDIUM_LINEAR_CP,
          "kinds");

    test_species(d);
    test_presets(nasa, Xair, Xexh);
    test_reference(d, nasa, Xair, Xexh);
    test_entropy_pressure(nasa, Xexh);
    test_entropy_pressure(lin, Xair);
    test_linear_accuracy(nasa, lin, Xair, "air");
    test_linear_accuracy(nasa, lin, Xexh, "exhaust");
    test_T_from_h(nasa, Xair, "NASA7 air");
    test_T_from_h(nasa, Xexh, "NASA7 exhaust");
    test_T_from_h(lin, Xair, "LINEAR_CP air");
    test_T_from_h(lin, Xexh, "LINEAR_CP exhaust");
    test_T_from_u(nasa, Xair, "NASA7 air");
    test_T_from_u(nasa, Xexh, "NASA7 exhaust");
    test_T_from_u(lin, Xair, "LINEAR_CP air");
    test_T_from_u(lin, Xexh, "LINEAR_CP exhaust");
    test_T_from_e_converged(nasa);
    test_T_from_u_props(nasa, Xair, "NASA7 air");
    test_T_from_u_props(nasa, Xexh, "NASA7 exhaust");
    test_T_from_u_props(lin, Xexh, "LINEAR_CP exhaust");
    test_T_isentropic(nasa, Xair, "NASA7 air");
    test_T_isentropic(nasa, Xexh, "NASA7 exhaust");
    test_T_isentropic_converged(nasa);
    test_T_isentropic(lin, Xair, "LINEAR_CP air");
    test_T_isentropic(lin, Xexh, "LINEAR_CP exhaust");
    test_T_mid(nasa);
    test_T_mid(lin);
    test_traces(nasa, Xair, "NASA7 air");
    test_traces(nasa, Xexh, "NASA7 exhaust");
    test_traces(lin, Xair, "LINEAR_CP air");
    test_traces(lin, Xexh, "LINEAR_CP exhaust");
    test_linear_s(nasa, lin, Xexh);
    test_errors(d);

    edl_medium_free(nasa);
    edl_medium_free(lin);
    edl_species_data_free(d);
    return check_done();
}
