"""The pitch model's equations, generated from its declaration (pitch.py) by codegen.py: do not edit.

Regenerate with `python -m wheelchair.codegen` after a change to the declaration or the generator.
"""
# ruff: noqa: E741  (the paper's symbol l)
import numpy as np


def positive(x):
    """1 where x > 0, else 0 (the Heaviside step, branch-free)."""
    return (x > 0.0) * 1.0


def kinematics(z, theta, gamma, p):
    """The wheelbase FT_x - RT_x, the tyre centres' x, the spring length |r_DE| and the seat's height."""
    d = p[18]
    a = p[19]
    b = p[20]
    n = p[21]
    h = p[22]
    f = p[23]
    d2 = p[24]
    e = p[25]
    user_x = p[31]
    user_z = p[32]
    k0 = np.cos(theta)
    k1 = np.sin(theta)
    k2 = d2*k0 - k1*n
    k3 = a*k1
    k4 = np.cos(gamma)
    k5 = d*k4 + k3
    wheelbase = k2 + k5
    x_f = k2
    x_r = -k5
    length = np.sqrt(((-a*k0 + e*np.sin(gamma) - f*k1 - h*k0) * (-a*k0 + e*np.sin(gamma) - f*k1 - h*k0)) + ((-e*k4 + f*k0 - h*k1 - k3) * (-e*k4 + f*k0 - h*k1 - k3)))
    seat_height = b + k0*user_z - k1*user_x + z
    return (wheelbase, x_f, x_r, length, seat_height)


def wheelbase_rate(z, theta, gamma, zd, thetad, gammad, p):
    """The rate of the wheelbase FT_x - RT_x."""
    d = p[18]
    a = p[19]
    n = p[21]
    d2 = p[24]
    k0 = np.cos(theta)
    wheelbase_rate = -d*gammad*np.sin(gamma) + thetad*(a*k0 - d2*np.sin(theta) - k0*n)
    return wheelbase_rate


def tyre_gaps(z, theta, gamma, U_f, U_r, p):
    """r0 - r_s of each tyre: > 0 while it touches the road."""
    r0_r = p[15]
    r0_f = p[16]
    d = p[18]
    a = p[19]
    b = p[20]
    n = p[21]
    d2 = p[24]
    k0 = np.cos(theta)
    k1 = -b - z
    gap_f = U_f + d2*np.sin(theta) + k0*n + k1 + r0_f
    gap_r = U_r + a*k0 - d*np.sin(gamma) + k1 + r0_r
    return (gap_f, gap_r)


def response(z, theta, gamma, beta, phi, zd, thetad, gammad, betad, phid, U_f, U_r, Ud_f, Ud_r, p):
    """Everything the equations of motion give at one state: q of M v' = q, v' = M^-1 q, the tyre loads, the spring length and tension, and the seat point's vertical acceleration."""
    m_s = p[0]
    m_c = p[1]
    m_ft = p[2]
    m_rt = p[3]
    theta_c = p[4]
    theta_rt = p[5]
    theta_ft = p[6]
    K_s = p[7]
    N_s = p[8]
    c_xr = p[9]
    d_xr = p[10]
    c_zr = p[11]
    c_xf = p[12]
    d_xf = p[13]
    c_zf = p[14]
    r0_r = p[15]
    r0_f = p[16]
    l = p[17]
    d = p[18]
    a = p[19]
    b = p[20]
    n = p[21]
    h = p[22]
    f = p[23]
    d2 = p[24]
    e = p[25]
    g = p[26]
    d_zf = p[27]
    d_zr = p[28]
    k_s = p[29]
    k_u = p[30]
    user_x = p[31]
    user_z = p[32]
    m_u = p[33]
    l_0 = p[34]
    x_f0 = p[35]
    x_r0 = p[36]
    k0 = np.sin(theta)
    k1 = a*k0
    k2 = np.cos(theta)
    k3 = k0*user_z + k2*user_x
    k4 = d2*k2
    k5 = k0*n
    k6 = k4 - k5
    k7 = np.cos(gamma)
    k8 = d*m_rt
    k9 = l*m_c
    k10 = k8 + k9
    k11 = (a * a)
    k12 = g*m_c
    k13 = g*m_ft
    k14 = g*m_rt
    k15 = g*m_u
    k16 = d2*k0 + k2*n
    k17 = (thetad * thetad)
    k18 = k17*m_ft
    k19 = k16*k18
    k20 = k0*user_x - k2*user_z
    k21 = k17*m_u
    k22 = k20*k21
    k23 = a*k2
    k24 = k17*k23
    k25 = (gammad * gammad)
    k26 = np.sin(gamma)
    k27 = k26*l
    k28 = k24 - k25*k27
    k29 = k28*m_c
    k30 = d*k26
    k31 = k24 - k25*k30
    k32 = k31*m_rt
    k33 = -b - z
    k34 = U_f + k16 + k33
    k35 = k34 + r0_f
    k36 = -k6
    k37 = np.maximum(0, c_zf*k35 + d_zf*(Ud_f - k36*thetad - zd)*positive(k35))
    k38 = U_r + k23 - k30 + k33 + r0_r
    k39 = d*k7
    k40 = np.maximum(0, c_zr*k38 + d_zr*(Ud_r - gammad*k39 - k1*thetad - zd)*positive(k38))
    k41 = f*k0
    k42 = h*k2
    k43 = k41 + k42
    k44 = e*k26 - k23 - k43
    k45 = e*k7
    k46 = h*k0
    k47 = f*k2
    k48 = -k1 - k45 - k46 + k47
    k49 = np.sqrt((k44 * k44) + (k48 * k48))
    k50 = 1/k49
    k51 = e*k26
    k52 = K_s*(k49 - l_0) + N_s*(gammad*k50*(k44*k45 + k48*k51) + k50*thetad*((1/2)*k44*(2*k1 + 2*k46 - 2*k47) + (1/2)*k48*(-2*k23 - 2*k41 - 2*k42)))
    k53 = -k52
    k54 = -k3
    k55 = k1*k17
    k56 = k25*k7*l + k55
    k57 = k25*k39 + k55
    k58 = -k16
    k59 = -U_r + b - k23 + k30 + z
    k60 = -c_xr*(-k1 - k39 - k59*phi - x_r0) - d_xr*(d*gammad*k26 - k23*thetad - k59*phid)
    k61 = -k34
    k62 = -c_xf*(-beta*k61 + k4 - k5 - x_f0) - d_xf*(-betad*k61 + k58*thetad)
    k63 = k44*k50
    k64 = k7*k8
    k65 = k7*k9
    M_0_0 = m_c + m_ft + m_rt + m_s + m_u
    M_0_1 = k1*m_c + k1*m_rt - k3*m_u - k6*m_ft
    M_0_2 = k10*k7
    M_1_1 = (d2 * d2)*m_ft + k11*m_c + k11*m_rt + (k_s * k_s)*m_s + (k_u * k_u)*m_u + m_ft*(n * n) + m_u*(user_x * user_x) + m_u*(user_z * user_z)
    M_1_2 = -a*k10*np.sin(gamma - theta)
    M_2_2 = (d * d)*m_rt + (l * l)*m_c + theta_c
    M_3_3 = theta_ft
    M_4_4 = theta_rt
    q_0 = -g*m_s - k12 - k13 - k14 - k15 - k19 - k22 - k29 - k32 + k37 + k40 + k44*k50*k52 + k44*k50*k53
    q_1 = a*k0*k40 + a*k0*k44*k50*k53 + a*k2*k56*m_c + a*k2*k57*m_rt - k1*k12 - k1*k14 - k1*k29 - k1*k32 - k13*k36 - k15*k54 - k18*k36*k58 - k19*k36 + k20*k21*k54 - k22*k54 - k23*k48*k50*k53 - k23*k60 + k36*k37 + k43*k48*k50*k52 - k52*k63*(k46 - k47) + k58*k62
    q_2 = d*k26*k60 + d*k40*k7 - g*k64 - g*k65 + k26*k48*k50*k53*l - k26*k56*k9 - k26*k57*k8 - k28*k65 - k31*k64 + k44*k50*k53*k7*l + k48*k50*k53*(-k27 + k51) - k53*k63*(-k45 + k7*l)
    q_3 = k34*k62
    q_4 = -k59*k60
    F_zf = k37
    F_zr = k40
    F_xf = k62
    F_xr = k60
    length = k49
    tension = k52
    D_0 = M_0_0
    L_1_0 = (M_0_1) / D_0
    L_2_0 = (M_0_2) / D_0
    D_1 = M_1_1 - L_1_0 * L_1_0 * D_0
    L_2_1 = (M_1_2 - L_2_0 * L_1_0 * D_0) / D_1
    D_2 = M_2_2 - L_2_0 * L_2_0 * D_0 - L_2_1 * L_2_1 * D_1
    D_3 = M_3_3
    D_4 = M_4_4
    w_0 = q_0
    w_1 = q_1 - L_1_0 * w_0
    w_2 = q_2 - L_2_0 * w_0 - L_2_1 * w_1
    w_3 = q_3
    w_4 = q_4
    phidd = w_4 / D_4
    betadd = w_3 / D_3
    gammadd = w_2 / D_2
    thetadd = w_1 / D_1 - L_2_1 * gammadd
    zdd = w_0 / D_0 - L_1_0 * thetadd - L_2_0 * gammadd
    s0 = np.cos(theta)
    s1 = np.sin(theta)
    seat_acc = (thetad * thetad)*(-s0*user_z + s1*user_x) + thetadd*(-s0*user_x - s1*user_z) + zdd
    return (q_0, q_1, q_2, q_3, q_4), (zdd, thetadd, gammadd, betadd, phidd), (F_zf, F_zr, F_xf, F_xr), length, tension, seat_acc
