#!/usr/bin/env python3
"""Generate the WE2011 engine model files from the published parameters.

    python3 tools/we2011_model_from_params.py [--params CSV] [--outdir DIR]

reads data/engines/we2011/we2011_scania13l_parameters.csv (name,value,unit,
description; vector values space-separated) and writes, next to it,
    we2011.yaml            actuators off: the model inputs drive the components
    we2011_actuators.yaml  with the VGT and EGR actuator dynamics
in the model-file format of docs/model-file.md.  Values are copied as the
text of the parameter file (full precision, no reformatting), so the model
files are a reproducible transcription.  Plain Python 3, standard library only.
"""
import argparse
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_PARAMS = os.path.join(HERE, "..", "data", "engines", "we2011",
                              "we2011_scania13l_parameters.csv")

# component parameter symbol <- (file parameter, element of a vector value)
MANIFOLD_IM = [("V", "V_im"), ("R", "R_a"), ("cp", "c_pa"), ("T", "T_im"),
               ("p_init", "p_im_Init"), ("X_O_init", "X_Oc")]
MANIFOLD_EM = [("V", "V_em"), ("R", "R_e"), ("cp", "c_pe"),
               ("p_init", "p_em_Init"), ("X_O_init", "X_Oc")]
CYLINDER = [("V_d", "V_d"), ("r_c", "r_c"), ("n_cyl", "n_cyl"), ("q_HV", "q_HV"),
            ("AFs", "AFs"), ("X_Oc", "X_Oc"), ("R_a", "R_a"), ("c_pa", "c_pa"),
            ("c_va", "c_va"), ("c_pe", "c_pe"), ("gamma_a", "gamma_a"),
            ("gamma_c", "gamma_c"),
            ("c_vol1", "c_volVec", 0), ("c_vol2", "c_volVec", 1), ("c_vol3", "c_volVec", 2),
            ("c_fric1", "c_fricVec", 0), ("c_fric2", "c_fricVec", 1),
            ("c_fric3", "c_fricVec", 2),
            ("eta_igch", "eta_igch"), ("eta_sc", "eta_sc"), ("x_cv", "x_cv"),
            ("T_w", "T_w"), ("h_tot", "h_tot"), ("d_pipe", "d_pipe"), ("l_pipe", "l_pipe"),
            ("n_pipe", "n_pipe"), ("x_r_Init", "x_r_Init"), ("T_1_Init", "T_1_Init")]
EGR_VALVE = [("A_egrmax", "A_egrmax"), ("R_e", "R_e"), ("c_pe", "c_pe"),
             ("c_egr1", "c_egr", 0), ("c_egr2", "c_egr", 1), ("c_egr3", "c_egr", 2),
             ("PI_egropt", "PI_egropt")]
TURBINE = [("A_vgtmax", "A_vgtmax"), ("R_e", "R_e"), ("c_pe", "c_pe"),
           ("gamma_e", "gamma_e"), ("K_t", "K_t"), ("c_f1", "c_f1"), ("c_f2", "c_f2"),
           ("c_vgt1", "c_vgt1"), ("c_vgt2", "c_vgt2"), ("R_t", "R_t"),
           ("BSR_opt", "BSR_opt"), ("eta_tmmax", "eta_tmmax"),
           ("c_m1", "c_mVec", 0), ("c_m2", "c_mVec", 1), ("c_m3", "c_mVec", 2),
           ("w_tlin", "w_tlin"), ("c_mlin", "c_mlin")]
COMPRESSOR = [("R_c", "R_c"), ("R_a", "R_a"), ("c_pa", "c_pa"), ("gamma_a", "gamma_a"),
              ("c_psi2", "c_psi2"), ("c_phi2", "c_phi2"),
              ("c_wpsi1", "c_wpsiVec", 0), ("c_wpsi2", "c_wpsiVec", 1),
              ("c_wpsi3", "c_wpsiVec", 2),
              ("c_wphi1", "c_wphiVec", 0), ("c_wphi2", "c_wphiVec", 1),
              ("c_wphi3", "c_wphiVec", 2),
              ("Q_c11", "Q_c", 0), ("Q_c12", "Q_c", 1), ("Q_c21", "Q_c", 2),
              ("Q_c22", "Q_c", 3),
              ("eta_cmax", "eta_cmax"), ("w_copt", "w_copt"), ("pi_copt", "pi_copt"),
              ("c_pi", "c_pi")]
AMBIENT = [("p", "p_amb"), ("T", "T_amb")]
INERTIA = [("J", "J_t"), ("w_init", "omega_t_Init")]
ACTUATOR_VGT = [("tau_dvgt", "tau_dvgt"), ("tau_vgt", "tau_vgt"), ("u_init", "uInit_vgt")]
ACTUATOR_EGR = [("tau_degr", "tau_degr"), ("tau_egr1", "tau_egr1"),
                ("tau_egr2", "tau_egr2"), ("K_egr", "K_egr"), ("u_init", "uInit_egr")]

OUTPUTS = [("p_im", "im.p"), ("p_em", "em.p"), ("X_Oim", "im.X_O"), ("X_Oem", "em.X_O"),
           ("w_t", "turbo.w"), ("n_t", "turbo.n_rpm"), ("W_c", "comp.W_c"),
           ("W_egr", "egr.W_egr"), ("W_ei", "cyl.W_ei"), ("W_eo", "cyl.W_eo"),
           ("W_t", "turb.W_t"), ("W_f", "cyl.W_f"), ("M_e", "cyl.M_e"),
           ("lambda_O", "cyl.lambda_O"), ("x_egr", "xegr.x_egr"), ("T_em", "cyl.T_em"),
           ("T_e", "cyl.T_e"), ("eta_c", "comp.eta_c"), ("eta_tm", "turb.eta_tm"),
           ("BSR", "turb.BSR"), ("PI_t", "turb.PI_t"), ("PI_c", "comp.PI_c"),
           ("P_c", "comp.P_c"), ("P_t_eta_m", "turb.P_t_eta_m"), ("x_r", "cyl.x_r"),
           ("T_1", "cyl.T_1"), ("X_Oe", "cyl.X_Oe")]


def read_params(path):
    """name -> list of value strings (as written in the file)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#")) if r]
    if rows[0][:2] != ["name", "value"]:
        sys.exit("%s: expected header 'name,value,...'" % path)
    params = {}
    for r in rows[1:]:
        vals = r[1].split()
        for v in vals:
            float(v)  # refuse what is not a number
        params[r[0]] = vals
    return params


def block(name, plugin, mapping, params, comment=None):
    lines = ["  %s:%s" % (name, "  # " + comment if comment else ""), "    plugin: %s" % plugin]
    for entry in mapping:
        sym, src = entry[0], entry[1]
        i = entry[2] if len(entry) > 2 else 0
        vals = params.get(src)
        if vals is None or i >= len(vals):
            sys.exit("parameter %s[%d] missing from the parameter file" % (src, i))
        ref = src if len(entry) == 2 else "%s[%d]" % (src, i)
        lines.append("    %-10s %-24s # %s" % (sym + ":", vals[i], ref))
    return lines


def model(params, source, actuators):
    name = "we2011_actuators" if actuators else "we2011"
    out = [
        "# WE2011 reference engine: Wahlstrom & Eriksson (2011), Proc. IMechE Part D 225(7),",
        "# 13 L six-cylinder truck diesel with VGT and EGR (doi 10.1177/0954407011398177).",
        "# GENERATED by tools/we2011_model_from_params.py from %s;" % source,
        "# do not edit by hand: change the parameter file or the script and regenerate.",
        "# Actuators %s." % ("ON: u_vgt and u_egr are commands to the actuator dynamics"
                             if actuators else
                             "OFF: u_vgt and u_egr drive the turbine and EGR valve directly"),
        "name: %s" % name,
        "medium: nasa7",
        "",
        "components:",
    ]
    out += block("amb", "edl.ambient", AMBIENT, params, "ambient air at p_amb, T_amb")
    out += block("im", "we2011.manifold", MANIFOLD_IM, params, "intake manifold at T_im")
    out += block("em", "we2011.manifold", MANIFOLD_EM, params,
                 "exhaust manifold, temperature T_em from the cylinder (input T_in)")
    out += block("cyl", "we2011.cylinder", CYLINDER, params)
    out += block("egr", "we2011.egr_valve", EGR_VALVE, params)
    out += block("turb", "we2011.turbine", TURBINE, params)
    out += block("comp", "we2011.compressor", COMPRESSOR, params)
    out += block("turbo", "edl.mech.inertia", INERTIA, params,
                 "turbo shaft: J_t dw_t/dt = (P_t eta_m - P_c) / w_t")
    out += ["  xegr:  # EGR fraction x_egr = W_egr / (W_c + W_egr)",
            "    plugin: we2011.egr_fraction"]
    if actuators:
        out += block("act_vgt", "we2011.actuator_vgt", ACTUATOR_VGT, params)
        out += block("act_egr", "we2011.actuator_egr", ACTUATOR_EGR, params)
    out += [
        "",
        "connections:",
        "  - [im.port, comp.out, egr.im, cyl.intake]",
        "  - [em.port, cyl.exhaust, turb.in, egr.em]",
        "  - [amb.port, comp.in, turb.out]",
        "  - [turbo.flange, comp.flange, turb.flange]",
        "  - [cyl.T_em, em.T_in]",
        "  - [comp.W_c, xegr.W_c]",
        "  - [egr.W_egr, xegr.W_egr]",
    ]
    if actuators:
        out += ["  - [act_vgt.u_act, turb.u_vgt]", "  - [act_egr.u_act, egr.u_egr]"]
    out += [
        "",
        "inputs:",
        "  n_e: cyl.n_e          # rpm",
        "  u_delta: cyl.u_delta  # mg/cycle/cylinder",
        "  u_egr: %s  # %%, 0 closed .. 100 open" % ("act_egr.u_egr" if actuators else "egr.u_egr"),
        "  u_vgt: %s  # %%, 20 .. 100 open" % ("act_vgt.u_vgt" if actuators else "turb.u_vgt"),
        "",
        "outputs:",
    ]
    outputs = OUTPUTS + ([("u_vgt_act", "act_vgt.u_act"), ("u_egr_act", "act_egr.u_act")]
                         if actuators else [])
    out += ["  %s: %s" % o for o in outputs]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=DEFAULT_PARAMS, help="parameter CSV")
    ap.add_argument("--outdir", default=None, help="directory of the model files "
                    "(default: the parameter file's)")
    a = ap.parse_args()
    params = read_params(a.params)
    outdir = a.outdir or os.path.dirname(os.path.abspath(a.params))
    source = os.path.basename(a.params)
    for actuators, fname in ((False, "we2011.yaml"), (True, "we2011_actuators.yaml")):
        path = os.path.join(outdir, fname)
        with open(path, "w") as f:
            f.write(model(params, source, actuators))
        print("wrote", path)


if __name__ == "__main__":
    main()
