/* Ker, Lin & Wang (2007), the coupled plant of eq 5-9 (the Python form is
 * models/ker.py, KerCoupled; the terms are written in its order). States, in the
 * paper's order X = (x, x', th_x, th_x', y, y', th_y, th_y'):
 *   (m + J/R^2) x'' - m (x th_x' + y th_y') th_x' = -m g sin th_x      (and y)
 *   M(x, y) (th_x'', th_y'') = (Q_x, Q_y),  M = [[Jx + m x^2, m x y], [m x y, Jy + m y^2]]
 *   Q_x = (F1 a1 + F2 a2 - m g x) cos th_x - m (2 x x' th_x' + x y' th_y' + y x' th_y')
 *   Q_y = (F1 b1 + F2 b2 - m g y) cos th_y - m (2 y y' th_y' + y x' th_x' + x y' th_x')
 * with Jx = J_px + J_b, Jy = J_py + J_b and A = m / (m + J_b/R^2). With coupled = false
 * the decoupled plant of eq 10-11 (KerDecoupled), two independent ball-and-beam systems:
 *   x'' = A (x th_x'^2 - g sin th_x)
 *   th_x'' = [(F1 a1 + F2 a2 - m g x) cos th_x - 2 m x x' th_x'] / (Jx + m x^2)  (and y) */

#include <math.h>

#include "model.h"

const char *model_check(const double *v) {
    const char *bad = ball_check(v);
    if (bad) return bad;
    if (!(v[VR_plate_J_px] > 0.0)) return "plate.J_px must be positive";
    if (!(v[VR_plate_J_py] > 0.0)) return "plate.J_py must be positive";
    return NULL;
}

void model_calculated(double *v) {
    v[VR_ball_J] = ball_calculated(v);
}

void model_derivatives(const double *p, const double *X, const double *w, double *dx) {
    const double x = X[0], xd = X[1], tx = X[2], txd = X[3];
    const double y = X[4], yd = X[5], ty = X[6], tyd = X[7];
    const double F1 = w[0], F2 = w[1];
    const double m = p[VR_ball_m], g = p[VR_g], A = p[VR_c];
    const double Jx = p[VR_plate_J_px] + p[VR_ball_J], Jy = p[VR_plate_J_py] + p[VR_ball_J];
    const double a1 = p[VR_actuator_a1], b1 = p[VR_actuator_b1];
    const double a2 = p[VR_actuator_a2], b2 = p[VR_actuator_b2];
    const double ctx = cos(tx), cty = cos(ty);
    dx[0] = xd;
    dx[2] = txd;
    dx[4] = yd;
    dx[6] = tyd;
    if (p[VR_coupled] == 0.0) {
        dx[1] = A * (x * txd * txd - g * sin(tx));
        dx[5] = A * (y * tyd * tyd - g * sin(ty));
        dx[3] = ((F1 * a1 + F2 * a2 - m * g * x) * ctx - 2 * m * x * xd * txd) / (Jx + m * x * x);
        dx[7] = ((F1 * b1 + F2 * b2 - m * g * y) * cty - 2 * m * y * yd * tyd) / (Jy + m * y * y);
        return;
    }
    const double s = x * txd + y * tyd;
    const double xdd = A * (s * txd - g * sin(tx));
    const double ydd = A * (s * tyd - g * sin(ty));
    const double Qx = (F1 * a1 + F2 * a2 - m * g * x) * ctx
                      - m * (2 * x * xd * txd + x * yd * tyd + y * xd * tyd);
    const double Qy = (F1 * b1 + F2 * b2 - m * g * y) * cty
                      - m * (2 * y * yd * tyd + y * xd * txd + x * yd * txd);
    const double Mxx = Jx + m * x * x, Mxy = m * x * y, Myy = Jy + m * y * y;
    const double det = Mxx * Myy - Mxy * Mxy;
    dx[1] = xdd;
    dx[3] = (Myy * Qx - Mxy * Qy) / det;
    dx[5] = ydd;
    dx[7] = (Mxx * Qy - Mxy * Qx) / det;
}

/* F_n, F_t: the force of the plate on the ball that this model's own x'', y'', th_x'',
 * th_y'' imply in Newton's law for the ball centre, in the plate plane as eq 5 (height
 * 0), plate angles as Rentsch's gimbal alpha = th_y, beta = -th_x -- the Python twin is
 * models/contact.py, contact_forces_ker. */
void model_outputs(double *p, const double *X, const double *w) {
    double dx[N_STATES], F[3];
    model_derivatives(p, X, w, dx);
    const double kin[6] = {X[6], X[7], dx[7], -X[2], -X[3], -dx[3]};
    contact_force(p[VR_ball_m], p[VR_g], 0.0, 0.0, X[0], X[4], X[1], X[5], kin, dx[1], dx[5], F);
    p[VR_F_n] = F[0];
    p[VR_F_t] = hypot(F[1], F[2]);
}
