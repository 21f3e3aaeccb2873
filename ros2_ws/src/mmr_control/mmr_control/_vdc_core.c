/* Copyright 2026 mmr engineers. Licensed under the Apache License, Version 2.0.
 *
 * mmr_control._vdc_core: the VDC evaluation of mmr_control.vdc (the numpy reference, VDCTree and
 * MMRVDC) as one compiled pass over the bodies. Thesis Ch. 2.2.1 (2.27)-(2.41) and Ch. 4.2.2
 * (4.9)-(4.14), (4.18)-(4.24); Appendix I for the regressors. Same equations, same order of the
 * bodies, same frames as the reference (docs/vdc_core.md); mmr_control.vdc_fast is the Python
 * side (it lays out the model and work arrays below and is what the laws call).
 *
 * Conventions (as the reference): twists [v; w], wrenches [f; n], every body vector in its own
 * frame B_k (the frame of joint k, origin on the joint axis); body 0 is the root frame (the
 * platform {v}, or the fixed base), body k + 1 the body of joint k; joints are listed parents
 * first. ^pU_k^T = [[R^T, -R^T S(p0)], [0, R^T]] with R = R0 exp(S(a) q) the orientation of B_k in
 * its parent and p0 the origin of B_k in the parent frame.
 *
 * model (float64, contiguous), written once by vdc_fast.py:
 *   [0] n  [1] has_root_body  [2] has_wheels  [3] wheel_0  [4] wheel_1  [5] grasp_body (or -1)
 *   then parent[n] (-1 = root), axis[n][3], R0[n][3][3], p0[n][3], J_v[6][2], U_grasp[6][6].
 * work (float64, contiguous, writable), nb = n + 1:
 *   V[nb][6], Vr[nb][6], dVr[nb][6], g[nb][3], Y[nb][6][13], F_star[nb][6], F[nb][6], tau[n],
 *   Ya[n][4], twist_error[nb][6], E[n][3][3] (E = R^T of the last evaluation).
 *
 * Inputs may be any float64 buffer (strided or not) of the exact shape; anything else raises
 * TypeError or ValueError and vdc_fast.py converts and retries (or raises the reference's
 * message).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

#define MAXJ 64 /* joints per tree (vdc_fast.py checks) */
#define HEADER 6

typedef struct {
  int n, nb, has_root, has_wheels, w0, w1, gb;
  const double *parent, *axis, *R0, *p0, *Jv, *Ug;
} Model;

typedef struct {
  double *V, *Vr, *dVr, *g, *Y, *Fs, *F, *tau, *Ya, *s, *E;
} Work;

static Py_ssize_t model_size(int n) { return HEADER + n + 3 * n + 9 * n + 3 * n + 12 + 36; }

static Py_ssize_t work_size(int n) {
  int nb = n + 1;
  return 6 * nb * 3 + 3 * nb + 78 * nb + 6 * nb * 2 + n + 4 * n + 6 * nb + 9 * n;
}

static int get_model(PyObject *obj, Py_buffer *view, Model *m) {
  if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
  const double *d = (const double *)view->buf;
  Py_ssize_t len = view->len / (Py_ssize_t)sizeof(double);
  if (view->itemsize != 8 || len < HEADER || d[0] < 1 || d[0] > MAXJ ||
      len != model_size((int)d[0])) {
    PyBuffer_Release(view);
    PyErr_SetString(PyExc_ValueError, "_vdc_core: not a model array of vdc_fast");
    return -1;
  }
  m->n = (int)d[0];
  m->nb = m->n + 1;
  m->has_root = d[1] != 0.0;
  m->has_wheels = d[2] != 0.0;
  m->w0 = (int)d[3];
  m->w1 = (int)d[4];
  m->gb = (int)d[5];
  m->parent = d + HEADER;
  m->axis = m->parent + m->n;
  m->R0 = m->axis + 3 * m->n;
  m->p0 = m->R0 + 9 * m->n;
  m->Jv = m->p0 + 3 * m->n;
  m->Ug = m->Jv + 12;
  return 0;
}

static int get_work(PyObject *obj, Py_buffer *view, const Model *m, Work *w) {
  if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
    return -1;
  if (view->itemsize != 8 || view->len != work_size(m->n) * (Py_ssize_t)sizeof(double)) {
    PyBuffer_Release(view);
    PyErr_SetString(PyExc_ValueError, "_vdc_core: not a work array of vdc_fast");
    return -1;
  }
  int nb = m->nb, n = m->n;
  double *d = (double *)view->buf;
  w->V = d;
  w->Vr = w->V + 6 * nb;
  w->dVr = w->Vr + 6 * nb;
  w->g = w->dVr + 6 * nb;
  w->Y = w->g + 3 * nb;
  w->Fs = w->Y + 78 * nb;
  w->F = w->Fs + 6 * nb;
  w->tau = w->F + 6 * nb;
  w->Ya = w->tau + n;
  w->s = w->Ya + 4 * n;
  w->E = w->s + 6 * nb;
  return 0;
}

/* Copy a float64 buffer of shape (d0,) (d1 == 0) or (d0, d1) into dst. None -> 1 (absent) if
 * optional, else an error. 0 on success, -1 with an exception set. */
static int read_array(PyObject *obj, const char *name, Py_ssize_t d0, Py_ssize_t d1,
                      int optional, double *dst) {
  if (obj == Py_None) {
    if (optional) return 1;
    PyErr_Format(PyExc_TypeError, "%s: an array is required", name);
    return -1;
  }
  Py_buffer v;
  if (PyObject_GetBuffer(obj, &v, PyBUF_RECORDS_RO) < 0) return -1;
  int ndim = d1 ? 2 : 1;
  const char *f = v.format ? v.format : "B";
  if (v.itemsize != 8 || !(strcmp(f, "d") == 0 || strcmp(f, "=d") == 0 || strcmp(f, "<d") == 0)) {
    PyBuffer_Release(&v);
    PyErr_Format(PyExc_TypeError, "%s: expected float64", name);
    return -1;
  }
  if (v.ndim != ndim || v.shape[0] != d0 || (ndim == 2 && v.shape[1] != d1)) {
    PyBuffer_Release(&v);
    PyErr_Format(PyExc_ValueError, "%s: wrong shape", name);
    return -1;
  }
  const char *b = (const char *)v.buf;
  if (ndim == 1) {
    for (Py_ssize_t i = 0; i < d0; i++) dst[i] = *(const double *)(b + i * v.strides[0]);
  } else {
    for (Py_ssize_t i = 0; i < d0; i++)
      for (Py_ssize_t j = 0; j < d1; j++)
        dst[i * d1 + j] = *(const double *)(b + i * v.strides[0] + j * v.strides[1]);
  }
  PyBuffer_Release(&v);
  return 0;
}

/* ----------------------------------------------------------------------------------- algebra */

static inline void cross(const double *a, const double *b, double *out) {
  double x = a[1] * b[2] - a[2] * b[1];
  double y = a[2] * b[0] - a[0] * b[2];
  double z = a[0] * b[1] - a[1] * b[0];
  out[0] = x;
  out[1] = y;
  out[2] = z;
}

static inline void mat3_vec(const double *M, const double *x, double *out) { /* out = M x */
  for (int i = 0; i < 3; i++) out[i] = M[3 * i] * x[0] + M[3 * i + 1] * x[1] + M[3 * i + 2] * x[2];
}

static inline void mat3t_vec(const double *M, const double *x, double *out) { /* out = M^T x */
  for (int i = 0; i < 3; i++) out[i] = M[i] * x[0] + M[3 + i] * x[1] + M[6 + i] * x[2];
}

/* ^pU_k^T x = [E (v - p0 x w); E w] for a twist x = [v; w] of the parent (4.2), (2.28). */
static inline void transport(const double *E, const double *p0, const double *x, double *out) {
  double t[3];
  cross(p0, x + 3, t);
  t[0] = x[0] - t[0];
  t[1] = x[1] - t[1];
  t[2] = x[2] - t[2];
  mat3_vec(E, t, out);
  mat3_vec(E, x + 3, out + 3);
}

/* E = R^T = exp(-S(a) q) R0^T with Rodrigues exp(-S(a) q) = I - sin q S(a) + (1 - cos q) S(a)^2,
 * as VDCTree.update_transforms. */
static void joint_rotation(const double *a, const double *R0, double q, double *E) {
  double K[9] = {0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0};
  double K2[9], RotT[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      K2[3 * i + j] = K[3 * i] * K[j] + K[3 * i + 1] * K[3 + j] + K[3 * i + 2] * K[6 + j];
  double s = sin(q), c1 = 1.0 - cos(q);
  for (int i = 0; i < 9; i++) RotT[i] = (i % 4 == 0 ? 1.0 : 0.0) - s * K[i] + c1 * K2[i];
  for (int i = 0; i < 3; i++) /* E = RotT R0^T */
    for (int j = 0; j < 3; j++)
      E[3 * i + j] = RotT[3 * i] * R0[3 * j] + RotT[3 * i + 1] * R0[3 * j + 1] +
                     RotT[3 * i + 2] * R0[3 * j + 2];
}

/* Y_B (6, 13) of Appendix I (2.34), corrected (AI-7), (AI-12) as rigid_body.fill_regressors:
 * w the actual angular velocity, Vr the required twist, acc = dVr + [^B g; 0]. */
static void regressor(const double *w, const double *Vr, const double *acc, double *Y) {
  double ox = w[0], oy = w[1], oz = w[2];
  double ux = Vr[0], uy = Vr[1], uz = Vr[2], wx = Vr[3], wy = Vr[4], wz = Vr[5];
  double alx = acc[3], aly = acc[4], alz = acc[5];
  double bx = acc[0] + oy * uz - oz * uy; /* (AI-1) */
  double by = acc[1] + oz * ux - ox * uz; /* (AI-5) */
  double bz = acc[2] + ox * uy - oy * ux; /* (AI-9) */
  double oxwx = ox * wx, oywy = oy * wy, ozwz = oz * wz;
  double oxwy = ox * wy, oxwz = ox * wz, oywx = oy * wx;
  double oywz = oy * wz, ozwx = oz * wx, ozwy = oz * wy;
  double y22 = alz + oxwy;  /* (AI-6) */
  double y32 = -aly + oxwz; /* (AI-10) */
  double y13 = -alz + oywx; /* (AI-3) */
  double y33 = alx + oywz;  /* (AI-11) */
  double y14 = aly + ozwx;  /* (AI-4) */
  double y24 = -alx + ozwy; /* (AI-8) */
  memset(Y, 0, 78 * sizeof(double));
#define Y_(i, j) Y[13 * (i) + (j)]
  Y_(0, 0) = bx;
  Y_(1, 0) = by;
  Y_(2, 0) = bz;
  Y_(0, 1) = -oywy - ozwz; /* (AI-2) */
  Y_(1, 1) = y22;
  Y_(2, 1) = y32;
  Y_(0, 2) = y13;
  Y_(1, 2) = -oxwx - ozwz; /* (AI-7) corrected */
  Y_(2, 2) = y33;
  Y_(0, 3) = y14;
  Y_(1, 3) = y24;
  Y_(2, 3) = -oxwx - oywy; /* (AI-12) corrected */
  Y_(3, 2) = bz;           /* (AI-13) */
  Y_(3, 3) = -by;          /* (AI-14) */
  Y_(3, 5) = y33;          /* (AI-15) */
  Y_(3, 6) = -y24;         /* (AI-16) */
  Y_(3, 7) = y32;
  Y_(3, 8) = -y22;
  Y_(3, 9) = ozwz - oywy;
  Y_(3, 10) = alx + oywz - ozwy;
  Y_(3, 11) = -ozwy;
  Y_(3, 12) = oywz;
  Y_(4, 1) = -bz;
  Y_(4, 3) = bx;
  Y_(4, 4) = -y32;
  Y_(4, 6) = y14;
  Y_(4, 7) = -y33;
  Y_(4, 8) = oxwx - ozwz;
  Y_(4, 9) = y13;
  Y_(4, 10) = ozwx;
  Y_(4, 11) = aly + ozwx - oxwz;
  Y_(4, 12) = -oxwz;
  Y_(5, 1) = by;
  Y_(5, 2) = -bx;
  Y_(5, 4) = y22;
  Y_(5, 5) = -y13;
  Y_(5, 7) = oywy - oxwx; /* (AI-37) */
  Y_(5, 8) = y24;         /* (AI-38) */
  Y_(5, 9) = -y14;        /* (AI-39) */
  Y_(5, 10) = -oywx;      /* (AI-40) */
  Y_(5, 11) = oxwy;       /* (AI-41) */
  Y_(5, 12) = alz + oxwy - oywx; /* (AI-42) */
#undef Y_
}

/* Backward pass (2.33)/(4.12)/(4.22): F_p += ^pU_k F_k = [R f; p0 x (R f) + R n], children
 * first (reverse list order), with R = E^T of the last forward pass. F holds F* (+ external
 * wrenches) on entry. */
static void backward_pass(const Model *m, const Work *w) {
  for (int k = m->n - 1; k >= 0; k--) {
    int b = k + 1, p = (int)m->parent[k] + 1;
    const double *E = w->E + 9 * k, *Fb = w->F + 6 * b;
    double f[3], nn[3], t[3];
    mat3t_vec(E, Fb, f);
    mat3t_vec(E, Fb + 3, nn);
    cross(m->p0 + 3 * k, f, t);
    double *Fp = w->F + 6 * p;
    for (int i = 0; i < 3; i++) {
      Fp[i] += f[i];
      Fp[3 + i] += t[i] + nn[i];
    }
  }
}

/* The model and work buffers of a call (args[0], args[1]); on failure nothing is held. */
static int open_model_work(PyObject *const *args, Py_buffer *mv, Model *m, Py_buffer *wv,
                           Work *w) {
  if (get_model(args[0], mv, m) < 0) return -1;
  if (get_work(args[1], wv, m, w) < 0) {
    PyBuffer_Release(mv);
    return -1;
  }
  return 0;
}

/* --------------------------------------------------------------------------------- evaluate */

static const char evaluate_doc[] =
    "evaluate(model, work, q, qd, qd_r, qdd_r, theta, gains, theta_a, gains_a, V0, Vr0, dVr0, "
    "R0, gravity, external, grasp_wrench) -> None\n\n"
    "One VDC evaluation into work (see mmr_control.vdc_fast). Optional inputs may be None.";

static PyObject *evaluate(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 17) {
    PyErr_SetString(PyExc_TypeError, "evaluate: 17 arguments expected");
    return NULL;
  }
  Py_buffer mv, wv;
  Model m;
  Work w;
  if (open_model_work(args, &mv, &m, &wv, &w) < 0) return NULL;
  const int n = m.n, nb = m.nb;
  double q[MAXJ], qd[MAXJ], qdr[MAXJ], qddr[MAXJ], theta[(MAXJ + 1) * 13];
  double K[(MAXJ + 1) * 6], th_a[MAXJ * 4], K_a[MAXJ], ext[(MAXJ + 1) * 6];
  double V0[6], Vr0[6], dVr0[6], R0[9], grav[3], Fe[6];
  int has[17] = {0};
  if (read_array(args[2], "q", n, 0, 0, q) < 0 || read_array(args[3], "qd", n, 0, 0, qd) < 0 ||
      read_array(args[4], "qd_r", n, 0, 0, qdr) < 0 ||
      read_array(args[5], "qdd_r", n, 0, 0, qddr) < 0 ||
      read_array(args[6], "theta", nb, 13, 0, theta) < 0 ||
      (has[7] = read_array(args[7], "gains", nb, 6, 1, K)) < 0 ||
      (has[8] = read_array(args[8], "theta_a", n, 4, 1, th_a)) < 0 ||
      (has[9] = read_array(args[9], "gains_a", n, 0, 1, K_a)) < 0 ||
      (has[10] = read_array(args[10], "V0", 6, 0, 1, V0)) < 0 ||
      (has[11] = read_array(args[11], "Vr0", 6, 0, 1, Vr0)) < 0 ||
      (has[12] = read_array(args[12], "dVr0", 6, 0, 1, dVr0)) < 0 ||
      (has[13] = read_array(args[13], "R0", 3, 3, 1, R0)) < 0 ||
      read_array(args[14], "gravity", 3, 0, 0, grav) < 0 ||
      (has[15] = read_array(args[15], "external", nb, 6, 1, ext)) < 0 ||
      (has[16] = read_array(args[16], "grasp_wrench", 6, 0, 1, Fe)) < 0) {
    PyBuffer_Release(&wv);
    PyBuffer_Release(&mv);
    return NULL;
  }
  /* read_array returns 1 for None: "has" means "given" */
  for (int i = 7; i < 17; i++) has[i] = has[i] == 0;

  /* Root frame: with the wheel map, (4.9) V_v = J_v [q̇_wR, q̇_wL], V_v^r = J_v q̇_w^r and
   * d/dt V_v^r = J_v q̈_w^r (J_v constant in {v}); else the given V0, Vr0, dVr0 (zeros). */
  double *V = w.V, *Vr = w.Vr, *dVr = w.dVr, *g = w.g;
  for (int i = 0; i < 6; i++) {
    if (m.has_wheels) {
      const double *J = m.Jv + 2 * i;
      V[i] = J[0] * qd[m.w0] + J[1] * qd[m.w1];
      Vr[i] = J[0] * qdr[m.w0] + J[1] * qdr[m.w1];
      dVr[i] = J[0] * qddr[m.w0] + J[1] * qddr[m.w1];
    } else {
      V[i] = has[10] ? V0[i] : 0.0;
      Vr[i] = has[11] ? Vr0[i] : 0.0;
      dVr[i] = has[12] ? dVr0[i] : 0.0;
    }
  }
  if (has[13])
    mat3t_vec(R0, grav, g); /* ^0 g = R0^T 𝔤 */
  else
    memcpy(g, grav, sizeof grav);

  /* Forward pass (2.28), parents first:
   *   V_k = Z_k q̇_k + ^pU_k^T V_p,  V_r,k = Z_k q̇_r,k + ^pU_k^T V_r,p,
   *   V̇_r,k = Z_k q̈_r,k + ^pU_k^T V̇_r,p + (^pU_k^T V_r,p) × (Z_k q̇_k),  ^k g = R^T ^p g. */
  for (int k = 0; k < n; k++) {
    int b = k + 1, p = (int)m.parent[k] + 1;
    const double *a = m.axis + 3 * k, *p0 = m.p0 + 3 * k;
    double *E = w.E + 9 * k;
    joint_rotation(a, m.R0 + 9 * k, q[k], E);
    transport(E, p0, V + 6 * p, V + 6 * b);
    transport(E, p0, Vr + 6 * p, Vr + 6 * b);
    transport(E, p0, dVr + 6 * p, dVr + 6 * b);
    double u[6], aq[3] = {a[0] * qd[k], a[1] * qd[k], a[2] * qd[k]}, t[3];
    memcpy(u, Vr + 6 * b, sizeof u); /* ^pU_k^T V_r,p */
    cross(u, aq, t);                 /* motion cross [v; w] × [0; a q̇] = [v × a q̇; w × a q̇] */
    for (int i = 0; i < 3; i++) dVr[6 * b + i] += t[i];
    cross(u + 3, aq, t);
    for (int i = 0; i < 3; i++) {
      dVr[6 * b + 3 + i] += t[i] + a[i] * qddr[k];
      V[6 * b + 3 + i] += a[i] * qd[k];
      Vr[6 * b + 3 + i] += a[i] * qdr[k];
    }
    mat3_vec(E, g + 3 * p, g + 3 * b);
  }

  /* Per body (2.34)/(2.35)/(4.21): F*_k = Y_k θ_k + K_k (V_r,k - V_k); twist_error = V_r - V. */
  for (int b = 0; b < nb; b++) {
    double *Fs = w.Fs + 6 * b, *s = w.s + 6 * b, *Y = w.Y + 78 * b;
    for (int i = 0; i < 6; i++) s[i] = Vr[6 * b + i] - V[6 * b + i];
    if (b > 0 || m.has_root) {
      double acc[6];
      memcpy(acc, dVr + 6 * b, sizeof acc);
      for (int i = 0; i < 3; i++) acc[i] += g[3 * b + i];
      regressor(V + 6 * b + 3, Vr + 6 * b, acc, Y);
      const double *th = theta + 13 * b;
      for (int i = 0; i < 6; i++) {
        double x = 0.0;
        for (int j = 0; j < 13; j++) x += Y[13 * i + j] * th[j];
        Fs[i] = x;
      }
    } else {
      memset(Fs, 0, 6 * sizeof(double)); /* a fixed base is no body of the VDC */
    }
    if (has[7])
      for (int i = 0; i < 6; i++) Fs[i] += K[6 * b + i] * s[i];
  }

  /* Backward pass (2.33)/(4.22) from F* and the external wrenches: the given ones, and
   * ^{B_m}U_{T_ie} ^{T_ie}F at the grasp body (4.20). */
  memcpy(w.F, w.Fs, 6 * nb * sizeof(double));
  if (has[15])
    for (int i = 0; i < 6 * nb; i++) w.F[i] += ext[i];
  if (has[16] && m.gb >= 0)
    for (int i = 0; i < 6; i++) {
      double x = 0.0;
      for (int j = 0; j < 6; j++) x += m.Ug[6 * i + j] * Fe[j];
      w.F[6 * m.gb + i] += x;
    }
  backward_pass(&m, &w);

  /* Joints (2.40)/(2.41)/(4.23)/(4.24): τ_k = Z_k^T F_k + Y_a θ_a + K_a (q̇_r - q̇), with
   * Y_a = [q̈_r, sign(q̇_r), q̇_r, 1] (AI-56). */
  for (int k = 0; k < n; k++) {
    const double *a = m.axis + 3 * k, *Fb = w.F + 6 * (k + 1);
    double t = a[0] * Fb[3] + a[1] * Fb[4] + a[2] * Fb[5];
    double *Ya = w.Ya + 4 * k;
    if (has[8]) {
      double x = qdr[k];
      Ya[0] = qddr[k];
      Ya[1] = isnan(x) ? x : (double)((x > 0.0) - (x < 0.0));
      Ya[2] = x;
      Ya[3] = 1.0;
      const double *ta = th_a + 4 * k;
      t += Ya[0] * ta[0] + Ya[1] * ta[1] + Ya[2] * ta[2] + Ya[3] * ta[3];
    }
    if (has[9]) t += K_a[k] * (qdr[k] - qd[k]);
    w.tau[k] = t;
  }
  /* (4.22)-(4.24): the platform's net wrench reaches the wheel motors, τ_w += J_v^T F_v. */
  if (m.has_wheels) {
    double t0 = 0.0, t1 = 0.0;
    for (int i = 0; i < 6; i++) {
      t0 += m.Jv[2 * i] * w.F[i];
      t1 += m.Jv[2 * i + 1] * w.F[i];
    }
    w.tau[m.w0] += t0;
    w.tau[m.w1] += t1;
  }
  PyBuffer_Release(&wv);
  PyBuffer_Release(&mv);
  Py_RETURN_NONE;
}

static const char backward_doc[] =
    "backward(model, work, external) -> None\n\n"
    "F of every body from work's F_star (+ external (nb, 6) or None) at the transforms of the "
    "last evaluate (2.33)/(4.22).";

static PyObject *backward(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 3) {
    PyErr_SetString(PyExc_TypeError, "backward: 3 arguments expected");
    return NULL;
  }
  Py_buffer mv, wv;
  Model m;
  Work w;
  if (open_model_work(args, &mv, &m, &wv, &w) < 0) return NULL;
  double ext[(MAXJ + 1) * 6];
  int has = read_array(args[2], "external", m.nb, 6, 1, ext);
  if (has < 0) {
    PyBuffer_Release(&wv);
    PyBuffer_Release(&mv);
    return NULL;
  }
  memcpy(w.F, w.Fs, 6 * m.nb * sizeof(double));
  if (has == 0)
    for (int i = 0; i < 6 * m.nb; i++) w.F[i] += ext[i];
  backward_pass(&m, &w);
  PyBuffer_Release(&wv);
  PyBuffer_Release(&mv);
  Py_RETURN_NONE;
}

static PyObject *sizes(PyObject *self, PyObject *arg) {
  (void)self;
  long n = PyLong_AsLong(arg);
  if (n == -1 && PyErr_Occurred()) return NULL;
  if (n < 1 || n > MAXJ) {
    PyErr_Format(PyExc_ValueError, "_vdc_core: 1 to %d joints, got %ld", MAXJ, n);
    return NULL;
  }
  return Py_BuildValue("nn", model_size((int)n), work_size((int)n));
}

static PyMethodDef methods[] = {
    {"evaluate", (PyCFunction)(void (*)(void))evaluate, METH_FASTCALL, evaluate_doc},
    {"backward", (PyCFunction)(void (*)(void))backward, METH_FASTCALL, backward_doc},
    {"sizes", sizes, METH_O, "sizes(n) -> (model length, work length) for n joints."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_vdc_core",
    "Compiled VDC evaluation of mmr_control.vdc_fast (thesis Ch. 2.2, 4.2).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__vdc_core(void) {
  PyObject *mod = PyModule_Create(&module);
  if (mod == NULL) return NULL;
  if (PyModule_AddIntConstant(mod, "MAXJ", MAXJ) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
