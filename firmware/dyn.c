/* dyn: leg inverse dynamics (recursive Newton-Euler). See dyn.h. */
#include "firmware/dyn.h"

#include <math.h>
#include <string.h>

#include "robot/hyq_urdf.h"

static void cross(const double a[3], const double b[3], double out[3])
{
    double o[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    memcpy(out, o, sizeof o);
}

/* out = R v, or R^T v */
static void mul(const dyn_mat3_t *R, const double v[3], double out[3])
{
    double o[3];
    for (int r = 0; r < 3; r++) {
        o[r] = R->m[r][0] * v[0] + R->m[r][1] * v[1] + R->m[r][2] * v[2];
    }
    memcpy(out, o, sizeof o);
}

static void mul_t(const dyn_mat3_t *R, const double v[3], double out[3])
{
    double o[3];
    for (int r = 0; r < 3; r++) {
        o[r] = R->m[0][r] * v[0] + R->m[1][r] * v[1] + R->m[2][r] * v[2];
    }
    memcpy(out, o, sizeof o);
}

static void matmul(const dyn_mat3_t *A, const dyn_mat3_t *B, dyn_mat3_t *C)
{
    dyn_mat3_t o;
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            o.m[r][c] = A->m[r][0] * B->m[0][c] + A->m[r][1] * B->m[1][c] + A->m[r][2] * B->m[2][c];
        }
    }
    *C = o;
}

/* URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll). */
static void rpy_matrix(const double rpy[3], dyn_mat3_t *R)
{
    double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]);
    double cy = cos(rpy[2]), sy = sin(rpy[2]);
    double o[3][3] = {{cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
                      {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
                      {-sp, cp * sr, cp * cr}};
    memcpy(R->m, o, sizeof o);
}

/* Rotation by angle q about the unit axis a (Rodrigues). */
static void axis_matrix(const double a[3], double q, dyn_mat3_t *R)
{
    double c = cos(q), s = sin(q), v = 1.0 - c;
    double o[3][3] = {
        {c + a[0] * a[0] * v, a[0] * a[1] * v - a[2] * s, a[0] * a[2] * v + a[1] * s},
        {a[1] * a[0] * v + a[2] * s, c + a[1] * a[1] * v, a[1] * a[2] * v - a[0] * s},
        {a[2] * a[0] * v - a[1] * s, a[2] * a[1] * v + a[0] * s, c + a[2] * a[2] * v}};
    memcpy(R->m, o, sizeof o);
}

void dyn_model_init(dyn_model_t *m)
{
    memset(m, 0, sizeof *m);
    for (int l = 0; l < HYQ_N_LEGS; l++) {
        const hyq_urdf_leg_t *u = &hyq_urdf_legs[l];
        dyn_leg_model_t *d = &m->leg[l];
        for (int j = 0; j < 3; j++) {
            rpy_matrix(u->joint[j].rpy_rad, &d->R[j]);
            memcpy(d->p_m[j], u->joint[j].xyz_m, sizeof d->p_m[j]);
            const double *a = u->joint[j].axis;
            double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            for (int i = 0; i < 3; i++) {
                d->axis[j][i] = n > 0.0 ? a[i] / n : (i == 2);
            }
            const hyq_urdf_inertial_t *in = &u->link[j];
            d->m_kg[j] = in->mass_kg;
            memcpy(d->c_m[j], in->com_m, sizeof d->c_m[j]);
            const double *t = in->inertia; /* ixx ixy ixz iyy iyz izz */
            double I[3][3] = {{t[0], t[1], t[2]}, {t[1], t[3], t[4]}, {t[2], t[4], t[5]}};
            memcpy(d->I[j].m, I, sizeof I);
        }
    }
}

void dyn_leg_id(const dyn_leg_model_t *m, const double q[3], const double qd[3],
                const double qdd[3], const double w0[3], const double dw0[3], const double a0[3],
                double tau_nm[3])
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    dyn_mat3_t E[3]; /* parent <- child at q */
    double w[3] = {0}, dw[3] = {0}, a[3];
    memcpy(w, w0 ? w0 : zero, sizeof w);
    memcpy(dw, dw0 ? dw0 : zero, sizeof dw);
    memcpy(a, a0, sizeof a);
    double F[3][3], N[3][3];
    /* forward: each link's motion, and the force and moment its motion needs */
    for (int i = 0; i < 3; i++) {
        dyn_mat3_t Rq;
        axis_matrix(m->axis[i], q[i], &Rq);
        matmul(&m->R[i], &Rq, &E[i]);
        const double *z = m->axis[i], *p = m->p_m[i];
        double t1[3], t2[3], t3[3];
        /* the origin's acceleration, with the parent's motion */
        cross(dw, p, t1);
        cross(w, p, t2);
        cross(w, t2, t3);
        double ap[3] = {a[0] + t1[0] + t3[0], a[1] + t1[1] + t3[1], a[2] + t1[2] + t3[2]};
        mul_t(&E[i], ap, a);
        double wp[3];
        mul_t(&E[i], w, wp);
        mul_t(&E[i], dw, dw);
        double qz[3] = {qd[i] * z[0], qd[i] * z[1], qd[i] * z[2]};
        cross(wp, qz, t1);
        for (int k = 0; k < 3; k++) {
            w[k] = wp[k] + qz[k];
            dw[k] = dw[k] + t1[k] + qdd[i] * z[k];
        }
        const double *c = m->c_m[i];
        cross(dw, c, t1);
        cross(w, c, t2);
        cross(w, t2, t3);
        for (int k = 0; k < 3; k++) {
            F[i][k] = m->m_kg[i] * (a[k] + t1[k] + t3[k]);
        }
        double Iw[3], Idw[3];
        mul(&m->I[i], w, Iw);
        mul(&m->I[i], dw, Idw);
        cross(w, Iw, t1);
        for (int k = 0; k < 3; k++) {
            N[i][k] = Idw[k] + t1[k];
        }
    }
    /* backward: what each joint transmits */
    double f[3] = {0}, n[3] = {0};
    for (int i = 2; i >= 0; i--) {
        double fc[3] = {0}, nc[3] = {0}, pxf[3] = {0};
        if (i < 2) {
            mul(&E[i + 1], f, fc);
            mul(&E[i + 1], n, nc);
            cross(m->p_m[i + 1], fc, pxf);
        }
        double cxF[3];
        cross(m->c_m[i], F[i], cxF);
        for (int k = 0; k < 3; k++) {
            f[k] = F[i][k] + fc[k];
            n[k] = N[i][k] + nc[k] + cxF[k] + pxf[k];
        }
        const double *z = m->axis[i];
        tau_nm[i] = n[0] * z[0] + n[1] * z[1] + n[2] * z[2];
    }
}

void dyn_leg_mass(const dyn_leg_model_t *m, const double q[3], dyn_mat3_t *M)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < 3; c++) {
        double e[3] = {0.0, 0.0, 0.0}, tau[3];
        e[c] = 1.0;
        dyn_leg_id(m, q, zero, e, NULL, NULL, zero, tau);
        for (int r = 0; r < 3; r++) {
            M->m[r][c] = tau[r];
        }
    }
}
