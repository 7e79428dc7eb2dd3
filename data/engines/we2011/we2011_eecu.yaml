# WE2011 engine (data/engines/we2011/we2011.yaml, actuators off) driven by the
# engine control unit edl.eecu.diesel: model inputs n_e [rpm], M_demand [N m] and
# motoring [0/1] as in WHTC/WHSC-type cycles; the ECU commands u_delta, u_egr and
# u_vgt from the measured boost (im.p), torque (cyl.M_e) and EGR fraction.
# The engine part below is a copy of the GENERATED we2011.yaml (from
# tools/we2011_model_from_params.py): copy it again when that file changes.
name: we2011_eecu
medium: nasa7

components:
  amb:  # ambient air at p_amb, T_amb
    plugin: edl.ambient
    p:         101111.34146341463       # p_amb
    T:         298.4636219512196        # T_amb
  im:  # intake manifold at T_im
    plugin: we2011.manifold
    V:         0.022                    # V_im
    R:         287.0                    # R_a
    cp:        1011.0                   # c_pa
    T:         300.6185731707316        # T_im
    p_init:    101111.34146341463       # p_im_Init
    X_O_init:  0.2314                   # X_Oc
  em:  # exhaust manifold, temperature T_em from the cylinder (input T_in)
    plugin: we2011.manifold
    V:         0.02                     # V_em
    R:         286.0                    # R_e
    cp:        1332.0                   # c_pe
    p_init:    101111.34146341463       # p_em_Init
    X_O_init:  0.2314                   # X_Oc
  cyl:
    plugin: we2011.cylinder
    V_d:       0.01274                  # V_d
    r_c:       17.0                     # r_c
    n_cyl:     6.0                      # n_cyl
    q_HV:      42900000.0               # q_HV
    AFs:       14.57                    # AFs
    X_Oc:      0.2314                   # X_Oc
    R_a:       287.0                    # R_a
    c_pa:      1011.0                   # c_pa
    c_va:      724.0                    # c_va
    c_pe:      1332.0                   # c_pe
    gamma_a:   1.3964088397790055       # gamma_a
    gamma_c:   1.35                     # gamma_c
    c_vol1:    -0.00020816619843224996  # c_volVec[0]
    c_vol2:    -0.0034465158052700592   # c_volVec[1]
    c_vol3:    1.1497021021059144       # c_volVec[2]
    c_fric1:   0.9727227568984633       # c_fricVec[0]
    c_fric2:   -0.6768830302567218      # c_fricVec[1]
    c_fric3:   0.5981891259721203       # c_fricVec[2]
    eta_igch:  0.6893563004149508       # eta_igch
    eta_sc:    1.1015294624801442       # eta_sc
    x_cv:      2.3370584441920436e-14   # x_cv
    T_w:       298.4636219512196        # T_w
    h_tot:     96.27545984019156        # h_tot
    d_pipe:    0.1                      # d_pipe
    l_pipe:    1.0                      # l_pipe
    n_pipe:    2.0                      # n_pipe
    x_r_Init:  0.0                      # x_r_Init
    T_1_Init:  300.64178823529403       # T_1_Init
  egr:
    plugin: we2011.egr_valve
    A_egrmax:  0.0004                   # A_egrmax
    R_e:       286.0                    # R_e
    c_pe:      1332.0                   # c_pe
    c_egr1:    -0.00011104237992346043  # c_egr[0]
    c_egr2:    0.01778061228607777      # c_egr[1]
    c_egr3:    0.0                      # c_egr[2]
    PI_egropt: 0.6500040483261396       # PI_egropt
  turb:
    plugin: we2011.turbine
    A_vgtmax:  0.0008455767262643882    # A_vgtmax
    R_e:       286.0                    # R_e
    c_pe:      1332.0                   # c_pe
    gamma_e:   1.2734225621414914       # gamma_e
    K_t:       2.89019266110711         # K_t
    c_f1:      1.9479627004385558       # c_f1
    c_f2:      -0.7763118932867504      # c_f2
    c_vgt1:    126.87193572285548       # c_vgt1
    c_vgt2:    117.14474688230767       # c_vgt2
    R_t:       0.04                     # R_t
    BSR_opt:   0.9755203161802092       # BSR_opt
    eta_tmmax: 0.818002726891074        # eta_tmmax
    c_m1:      1.3563440681098633       # c_mVec[0]
    c_m2:      2769.2092015766916       # c_mVec[1]
    c_m3:      0.010000098744565608     # c_mVec[2]
  comp:
    plugin: we2011.compressor
    R_c:       0.04                     # R_c
    R_a:       287.0                    # R_a
    c_pa:      1011.0                   # c_pa
    gamma_a:   1.3964088397790055       # gamma_a
    c_psi2:    0.0                      # c_psi2
    c_phi2:    0.0                      # c_phi2
    c_wpsi1:   1.0882051052898697e-08   # c_wpsiVec[0]
    c_wpsi2:   -0.00017319760359675625  # c_wpsiVec[1]
    c_wpsi3:   1.0286164756408622       # c_wpsiVec[2]
    c_wphi1:   -1.4297782685109732e-08  # c_wphiVec[0]
    c_wphi2:   -0.0015498814145503597   # c_wphiVec[1]
    c_wphi3:   29.646172151290827       # c_wphiVec[2]
    Q_c11:     3.091897768531849        # Q_c[0]
    Q_c12:     -2.4823201383170015      # Q_c[1]
    Q_c21:     -2.4823201383170015      # Q_c[2]
    Q_c22:     2.1478559620438133       # Q_c[3]
    eta_cmax:  0.7363607879724583       # eta_cmax
    w_copt:    0.27533757461959213      # w_copt
    pi_copt:   1.045517746825637        # pi_copt
    c_pi:      0.2707594738764899       # c_pi
  turbo:  # turbo shaft: J_t dw_t/dt = (P_t eta_m - P_c) / w_t
    plugin: edl.mech.inertia
    J:         0.0002                   # J_t
    w_init:    5235.987755982988        # omega_t_Init
  xegr:  # EGR fraction x_egr = W_egr / (W_c + W_egr)
    plugin: we2011.egr_fraction
  ecu:  # engine control unit, tuned for this engine
    plugin: edl.eecu.diesel
    V_d:       0.01274                  # V_d
    n_cyl:     6.0                      # n_cyl
    q_HV:      42900000.0               # q_HV
    e:         0.43362338676497814      # eta_igch (1 - r_c^(1 - gamma_c))
    c_fr0:     0.5981891259721203       # c_fricVec[2]
    c_fr1:     -0.6768830302567218      # c_fricVec[1]
    c_fr2:     0.9727227568984633       # c_fricVec[0]
    AFs:       14.57                    # AFs
    T_im:      300.6185731707316        # T_im
    R_a:       287.0                    # R_a
    u_vgt_min: 20.0                     # the model's VGT range
    u_vgt_max: 100.0
    u_delta_max: 250.0                  # the model's fuel range
    eta_v_est: 0.93                     # eta_vol of the model at 1.5 bar, 1500 rpm
    # tuned on tests/data/eecu/torque_steps.csv (load steps 400..1800 N m,
    # 1200..1800 rpm): the torque error of a load step is then set by the
    # turbocharger lag through the smoke limiter, not by the gains
    K_i:        5.0                     # 1/s, torque integrator bandwidth
    k_pump:     0.15                    # p_em - p_im ~ 0.15 (p_im - p_amb) near the VGT optimum
    lambda_set: 2.4                     # boost schedule: charge/fuel 2.4 AFs
    p_im_set_max: 3.0e5
    K_p_vgt:    2.0e-4                  # %/Pa (20 %/bar)
    K_i_vgt:    5.0e-5                  # %/(Pa s)
    u_egr_pl:   80.0                    # EGR open 80 % at part load
    dp_egr_off: 5.0e4                   # EGR closed while the boost lags 0.5 bar

connections:
  - [im.port, comp.out, egr.im, cyl.intake]
  - [em.port, cyl.exhaust, turb.in, egr.em]
  - [amb.port, comp.in, turb.out]
  - [turbo.flange, comp.flange, turb.flange]
  - [cyl.T_em, em.T_in]
  - [comp.W_c, xegr.W_c]
  - [egr.W_egr, xegr.W_egr]
  - [ecu.u_delta, cyl.u_delta]
  - [ecu.u_egr, egr.u_egr]
  - [ecu.u_vgt, turb.u_vgt]
  - [cyl.M_e, ecu.M_e]
  - [im.p, ecu.p_im]
  - [xegr.x_egr, ecu.x_egr]

inputs:
  n_e:                  # rpm
    to: [cyl.n_e, ecu.n_e]
  M_demand: ecu.M_demand  # N m
  motoring:               # 0/1, a flag per cycle row
    to: ecu.motoring
    default: 0
    interpolation: hold
  p_amb:                  # Pa, as amb.p
    to: ecu.p_amb
    default: 101111.34146341463

outputs:
  p_im: im.p
  p_em: em.p
  X_Oim: im.X_O
  X_Oem: em.X_O
  w_t: turbo.w
  n_t: turbo.n_rpm
  W_c: comp.W_c
  W_egr: egr.W_egr
  W_ei: cyl.W_ei
  W_eo: cyl.W_eo
  W_t: turb.W_t
  W_f: cyl.W_f
  M_e: cyl.M_e
  lambda_O: cyl.lambda_O
  x_egr: xegr.x_egr
  T_em: cyl.T_em
  T_e: cyl.T_e
  eta_c: comp.eta_c
  eta_tm: turb.eta_tm
  BSR: turb.BSR
  PI_t: turb.PI_t
  PI_c: comp.PI_c
  P_c: comp.P_c
  P_t_eta_m: turb.P_t_eta_m
  x_r: cyl.x_r
  T_1: cyl.T_1
  X_Oe: cyl.X_Oe
  M_demand: ecu.M_demand
  motoring: ecu.motoring
  u_delta: ecu.u_delta
  u_vgt: ecu.u_vgt
  u_egr: ecu.u_egr
  p_im_set: ecu.p_im_set
  M_ff: ecu.M_ff
  u_delta_smoke: ecu.u_delta_smoke
  lambda_est: ecu.lambda_est
  fuel_limit: ecu.fuel_limit
  x_I: ecu.x_I
  x_vgt: ecu.x_vgt
