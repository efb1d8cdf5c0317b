"""Fixed C text of the exported library (the robot-specific parts come from c_project.py).

``pkm_X`` / ``PKM_X`` are replaced by ``pkm_<name>`` / ``PKM_<NAME>``; ``@NAME@`` markers by the
generated pieces.
"""

HEADER_TYPES = r"""
/* Status of every call. 1..7 are the evaluator kernel's, the same as the Python runtime's verdicts
   (see pkm_X_result.failed_leg / .detail / .failed_joint / .bound). */
typedef enum pkm_X_status {
    PKM_X_OK = 0,
    PKM_X_IK_NOT_CONVERGED = 1,    /* leg IK did not converge: pose outside the workspace        */
    PKM_X_OFF_MOTION_SPACE = 2,    /* coupling point off the directions the leg can move         */
    PKM_X_LEG_SINGULAR = 3,        /* leg Jacobian singular or condition > max_condition          */
    PKM_X_PARALLEL_SINGULAR = 4,   /* J_s^qa singular or condition > max_condition                */
    PKM_X_NONFINITE_RESULT = 5,    /* the model produced NaN/inf                                   */
    PKM_X_OTHER_ASSEMBLY_MODE = 6, /* the pose is reachable only in another assembly mode than
                                      the one of ik_seed at home (branch signature, ik.py)         */
    PKM_X_OUTSIDE_JOINT_LIMITS = 7, /* a leg joint outside its limits (values.joint_limits)        */
    PKM_X_NONFINITE_INPUT = 8,     /* NaN or inf in the state                                      */
    PKM_X_BAD_QUATERNION = 9,      /* | |q| - 1 | > quaternion_tolerance                           */
    PKM_X_DOF_VIOLATION = 10,      /* motion in a direction that is not a platform DOF (> 1e-9)   */
    PKM_X_INVALID_ARGUMENT = 11,   /* NULL pointer, index out of range                             */
    PKM_X_INVALID_VALUES = 12,     /* non-finite value, mass <= 0, values not updated              */
    PKM_X_NOT_INITIALISED = 13     /* workspace not initialised by pkm_X_workspace_init()          */
} pkm_X_status;

/* Inertial parameters of one body in the model's parameter form (PKM_X_PARAMETER_FORM):
@BODY_DOC@ */
typedef struct pkm_X_body {
    double @BODY_FIELDS@;
} pkm_X_body;

/* A payload rigidly attached to the platform: mass (kg), CoM (m, frame P), inertia about its CoM
   [xx, yy, zz, xy, xz, yz] (kg m^2, frame P). */
typedef struct pkm_X_payload {
    double mass, com[3], inertia[6];
} pkm_X_payload;

/* Named constants of the definition (SI). Set them with pkm_X_set_constants(): the geometry,
   chain values and inertial parameters that are expressions of them are re-evaluated. */
typedef struct pkm_X_constants {
@CONSTANT_FIELDS@
} pkm_X_constants;

/* Leg i: frame A_i in frame 0 (rotation row-major, position in m) and coupling point B_i in frame P. */
typedef struct pkm_X_leg {
    double base_rotation[9];
    double base_position[3];
    double coupling[3];
    double ik_seed[PKM_X_N_LEG_JOINTS];   /* assembly mode: IK start at home (values_update) */
} pkm_X_leg;

/* Numerical settings (defaults as the Python runtime: pkm_dynamics/ik.py, model.py). */
typedef struct pkm_X_options {
    double ik_tolerance;          /* m, coupling-point residual (1e-12)                    */
    double plane_tolerance;       /* m, residual in a direction the leg cannot move (1e-9) */
    double max_iterations;        /* Newton iterations per leg (60)                        */
    double max_step;              /* rad or m per Newton step (0.5)                        */
    double max_condition;         /* 1-norm condition of a leg Jacobian or J_s^qa (1e6)    */
    double quaternion_tolerance;  /* allowed | |q| - 1 | before normalising (1e-6)         */
    double dof_tolerance;         /* allowed motion in a non-free direction (1e-9)         */
} pkm_X_options;

/* All values of one dimensioning (read-only while evaluating; share it between threads).
   After changing a field directly call pkm_X_values_update(); the setters do it. */
typedef struct pkm_X_values {
    pkm_X_constants constants;
    double chain[PKM_X_N_CHAIN_STORED];   /* MDH entries that are expressions: PKM_X_CHAIN_NAMES */
    pkm_X_body links[PKM_X_N_LEG_JOINTS]; /* body k in MDH frame k, shared by every leg */
    pkm_X_body platform;                  /* the platform alone, frame P */
    pkm_X_payload payload;                /* added to the platform */
    double gravity[3];                    /* m/s^2, frame 0 */
    pkm_X_leg legs[PKM_X_N_LEGS];
    double home_position[3];              /* m, frame 0; fixed coordinates of reduced-DOF robots */
    double home_rotation[9];              /* row-major */
    double joint_limits[PKM_X_N_LEG_JOINTS][2];   /* [lo, hi] rad or m per leg joint, +-HUGE_VAL: none */
    pkm_X_options options;
    /* derived by pkm_X_values_update(): the generated code's inputs */
    double packed_parameters[PKM_X_N_PARAMETERS];  /* order: PKM_X_PARAMETER_NAMES */
    double packed_geometry[PKM_X_N_GEOMETRY];      /* per leg base_rotation, base_position, coupling;
                                                      MDH rows, universal pairs, limits, home solution,
                                                      its branch signatures and cos/sin of the rows'
                                                      constant angles (c_kernel.py) */
    double packed_options[5];
    int ready;                                     /* 1 after a successful update */
} pkm_X_values;

/* Platform state (robot-definition.md): frame 0, twist = [v of the origin of P; omega]. */
typedef struct pkm_X_state {
    double position[3];              /* m */
    double quaternion[4];            /* x, y, z, w (normalised if within quaternion_tolerance) */
    double linear_velocity[3];       /* m/s */
    double angular_velocity[3];      /* rad/s */
    double linear_acceleration[3];   /* m/s^2 */
    double angular_acceleration[3];  /* rad/s^2 (d omega / dt) */
} pkm_X_state;

/* Everything one call computes. tau_s rows: the free platform DOF in the order x y z rx ry rz. */
typedef struct pkm_X_result {
    double actuator_efforts[PKM_X_N_ACTUATORS];    /* N m (revolute) / N (prismatic), leg order */
    double platform_wrench[PKM_X_DOF];             /* tau_s: [F; M about P], frame 0, free rows */
    double leg_joint_positions[PKM_X_N_LEGS][PKM_X_N_LEG_JOINTS];
    double leg_joint_velocities[PKM_X_N_LEGS][PKM_X_N_LEG_JOINTS];
    double leg_joint_accelerations[PKM_X_N_LEGS][PKM_X_N_LEG_JOINTS];
    double actuator_positions[PKM_X_N_ACTUATORS];
    double actuator_velocities[PKM_X_N_ACTUATORS];
    double actuator_accelerations[PKM_X_N_ACTUATORS];
    double inverse_jacobian[PKM_X_DOF][PKM_X_DOF]; /* J_s^qa: qd_a = J [v; omega] (free rows) */
    int failed_leg;                                /* 0-based leg of a leg error, else -1 */
    double detail;                                 /* residual (m), condition number, differing
                                                      branch bits (6) or the joint value (7) */
    int failed_joint;                              /* 0-based leg joint (OUTSIDE_JOINT_LIMITS), else -1 */
    double bound;                                  /* the violated limit (OUTSIDE_JOINT_LIMITS) */
    int ik_evaluations;                            /* leg kinematics evaluated (Newton, all legs) */
} pkm_X_result;

/* Per-caller workspace: the IK warm start. One per thread / stream; no sharing. */
typedef struct pkm_X_workspace {
    double q[PKM_X_N_LEGS * PKM_X_N_LEG_JOINTS];       /* last IK solution (warm start) */
    double q_home[PKM_X_N_LEGS * PKM_X_N_LEG_JOINTS];  /* solution at home (reset target) */
    int initialised;
} pkm_X_workspace;

/* Fill v with the definition's values (exactly the Python runtime's parameter vector). */
void pkm_X_default_values(pkm_X_values *v);
/* Re-derive the packed inputs after editing v's fields; checks finiteness and masses, and solves
   the IK at home from the legs' ik_seed (the assembly mode; its status if home is not reached). */
pkm_X_status pkm_X_values_update(pkm_X_values *v);
/* Set all constants / one constant (index PKM_X_CONSTANT_<name>) and re-evaluate what depends on
   them (geometry, chain values, inertial parameters, gravity, home). v unchanged on error. */
pkm_X_status pkm_X_set_constants(pkm_X_values *v, const pkm_X_constants *c);
pkm_X_status pkm_X_set_constant(pkm_X_values *v, int index, double value);
/* Payload rigidly attached to the platform (replaces the previous one; mass 0 removes it). */
pkm_X_status pkm_X_set_payload(pkm_X_values *v, double mass, const double com[3], const double inertia[6]);
pkm_X_status pkm_X_set_gravity(pkm_X_values *v, const double gravity[3]);
/* The warm start at the home solution of v (the assembly mode of ik_seed). */
pkm_X_status pkm_X_workspace_init(pkm_X_workspace *ws, const pkm_X_values *v);
void pkm_X_workspace_reset(pkm_X_workspace *ws);
/* Inverse dynamics of one state: tau_a, tau_s, leg joints, actuator positions and velocities.
   On error the result holds failed_leg/detail and the warm start is unchanged. */
pkm_X_status pkm_X_inverse_dynamics(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    pkm_X_result *r);
/* M (DOF x DOF, row-major), c, g in quasi-coordinates at s (accelerations ignored):
   tau_s = M [a; dw] + c + g. */
pkm_X_status pkm_X_dynamics_terms(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                  double *mass_matrix, double *coriolis, double *gravity);
/* Regressor Y (DOF x PKM_X_N_REGRESSOR, row-major): tau_s = Y p, p = DynPar 2 values of
   PKM_X_REGRESSOR_NAMES (links shared by the legs, then the platform). */
pkm_X_status pkm_X_regressor(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s, double *regressor);
/* J_s^qa (DOF x DOF, row-major) at the pose of s: qd_a = J [v; omega] (free rows). */
pkm_X_status pkm_X_inverse_jacobian(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    double *jacobian);
/* Forward dynamics (simulation): accel (DOF, free rows of [a; dw], frame 0) from the pose and twist
   of s under tau_a (N*m / N) and an optional external wrench w_ext (DOF free rows of [F; M about
   the origin of P], frame 0, or NULL): M s'' = J_s^qa^T tau_a + w_ext - c - g. */
pkm_X_status pkm_X_forward_dynamics(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    const double *tau_a, const double *w_ext, double *accel);
/* Static text of a status: pkm_X_status_name() "IK_NOT_CONVERGED", pkm_X_status_string() a sentence. */
const char *pkm_X_status_name(pkm_X_status status);
const char *pkm_X_status_string(pkm_X_status status);
"""

SOURCE_API = r"""
/* ---- values ---- */
static int pkm_X_finite(const double *a, int n)
{
    int i;
    for (i = 0; i < n; i++) if (!(fabs(a[i]) < HUGE_VAL)) return 0;
    return 1;
}

/* DynPar 2 numbers of mass m, CoM c, inertia about the CoM i6 (Steiner). */
static void pkm_X_dynpar2(double m, const double *c, const double *i6, double *out)
{
    double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    out[0] = m; out[1] = m * c[0]; out[2] = m * c[1]; out[3] = m * c[2];
    out[4] = i6[0] + m * (cc - c[0] * c[0]); out[5] = i6[1] + m * (cc - c[1] * c[1]);
    out[6] = i6[2] + m * (cc - c[2] * c[2]); out[7] = i6[3] - m * c[0] * c[1];
    out[8] = i6[4] - m * c[0] * c[2]; out[9] = i6[5] - m * c[1] * c[2];
}

static void pkm_X_axis_rotation(char axis, double angle, double *r)
{
    double c = cos(angle), s = sin(angle);
    int i;
    for (i = 0; i < 9; i++) r[i] = 0.0;
    if (axis == 'x') { r[0] = 1.0; r[4] = c; r[5] = -s; r[7] = s; r[8] = c; }
    else if (axis == 'y') { r[0] = c; r[2] = s; r[4] = 1.0; r[6] = -s; r[8] = c; }
    else { r[0] = c; r[1] = -s; r[3] = s; r[4] = c; r[8] = 1.0; }
}

static void pkm_X_matmul3(const double *a, const double *b, double *out)
{
    int i, j;
    for (i = 0; i < 3; i++) for (j = 0; j < 3; j++)
        out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

/* R = R_a1(e0) R_a2(e1) R_a3(e2), the robot's Euler convention (robot-definition.md). */
static void pkm_X_euler_matrix(const double *e, double *r)
{
    static const char convention[4] = "@EULER@";
    double a[9], b[9], ab[9];
    pkm_X_axis_rotation(convention[0], e[0], a);
    pkm_X_axis_rotation(convention[1], e[1], b);
    pkm_X_matmul3(a, b, ab);
    pkm_X_axis_rotation(convention[2], e[2], a);
    pkm_X_matmul3(ab, a, r);
}

/* The body of mass m, CoM c, inertia i6 about the CoM in the model's parameter form. */
static void pkm_X_body_from_com(double m, const double *c, const double *i6, pkm_X_body *b)
{
    double p[10];
    @BODY_FROM_COM@
}

/* Platform + payload in the model's parameter form (DynPar 2 adds; DynPar 1 re-centres). */
static void pkm_X_platform_with_payload(const pkm_X_values *v, double *out)
{
    const pkm_X_body *b = &v->platform;
    const pkm_X_payload *pl = &v->payload;
    double p2[10], l2[10];
    int k;
    @PLATFORM_DYNPAR2@
    pkm_X_dynpar2(pl->mass, pl->com, pl->inertia, l2);
    for (k = 0; k < 10; k++) p2[k] += l2[k];
    @PLATFORM_OUT@
}

static int pkm_X_body_finite(const pkm_X_body *b)
{
    const double a[10] = {@BODY_MEMBERS_B@};
    return pkm_X_finite(a, 10);
}

static int pkm_X_values_finite(const pkm_X_values *v)
{
    const pkm_X_options *o = &v->options;
    const double opts[7] = {o->ik_tolerance, o->plane_tolerance, o->max_iterations, o->max_step, o->max_condition,
                            o->quaternion_tolerance, o->dof_tolerance};
    const double payload[4] = {v->payload.mass, v->payload.com[0], v->payload.com[1], v->payload.com[2]};
    int i;
@CONSTANTS_FINITE@
    if (!pkm_X_finite(v->chain, PKM_X_N_CHAIN_STORED) || !pkm_X_finite(v->gravity, 3) || !pkm_X_finite(opts, 7)
        || !pkm_X_body_finite(&v->platform) || !pkm_X_finite(payload, 4) || !pkm_X_finite(v->payload.inertia, 6)
        || !pkm_X_finite(v->home_position, 3) || !pkm_X_finite(v->home_rotation, 9)) return 0;
    for (i = 0; i < PKM_X_N_LEG_JOINTS; i++) if (!pkm_X_body_finite(&v->links[i])) return 0;
    for (i = 0; i < PKM_X_N_LEGS; i++)
        if (!pkm_X_finite(v->legs[i].base_rotation, 9) || !pkm_X_finite(v->legs[i].base_position, 3)
            || !pkm_X_finite(v->legs[i].coupling, 3) || !pkm_X_finite(v->legs[i].ik_seed, PKM_X_N_LEG_JOINTS)) return 0;
    return 1;
}

pkm_X_status pkm_X_values_update(pkm_X_values *v)
{
    double platform[10], *P, *G, X[21] = {0.0}, qq[NLEGS * NT], info[NINFO] = {0.0};
    int i, k, st;
    if (!v) return PKM_X_INVALID_ARGUMENT;
    v->ready = 0;
    if (!pkm_X_values_finite(v)) return PKM_X_INVALID_VALUES;
    for (k = 0; k < PKM_X_N_LEG_JOINTS; k++) if (!(v->links[k].m > 0.0)) return PKM_X_INVALID_VALUES;
    if (!(v->platform.m > 0.0) || !(v->payload.mass >= 0.0)) return PKM_X_INVALID_VALUES;
    if (!(v->options.max_iterations >= 1.0 && v->options.max_iterations <= 999.0)) return PKM_X_INVALID_VALUES;
    pkm_X_platform_with_payload(v, platform);
    P = v->packed_parameters;
    G = v->packed_geometry;
@PACK@
    for (i = 0; i < PKM_X_N_LEGS; i++) {
        for (k = 0; k < 9; k++) G[15 * i + k] = v->legs[i].base_rotation[k];
        for (k = 0; k < 3; k++) { G[15 * i + 9 + k] = v->legs[i].base_position[k]; G[15 * i + 12 + k] = v->legs[i].coupling[k]; }
        for (k = 0; k < NT; k++) qq[i * NT + k] = v->legs[i].ik_seed[k];
    }
@PACK_CHAIN@
    for (k = 0; k < NT; k++) {
        if (!(v->joint_limits[k][0] <= v->joint_limits[k][1])) return PKM_X_INVALID_VALUES;
        G[G_LIMITS + 2 * k] = v->joint_limits[k][0]; G[G_LIMITS + 2 * k + 1] = v->joint_limits[k][1];
    }
    v->packed_options[0] = v->options.ik_tolerance; v->packed_options[1] = v->options.plane_tolerance;
    v->packed_options[2] = v->options.max_iterations; v->packed_options[3] = v->options.max_step;
    v->packed_options[4] = v->options.max_condition;
    for (k = 0; k < 9; k++) X[k] = v->home_rotation[k];
    st = pkm_core_home(X, v->home_position, qq, P, G, v->packed_options, info);   /* any leg condition at home */
    if (st) return (pkm_X_status)st;
    v->ready = 1;
    return PKM_X_OK;
}

/* Every value that the definition gives as an expression, at the constants in v. */
static void pkm_X_evaluate_definition(pkm_X_values *v)
{
    const pkm_X_constants *c = &v->constants;
@EVALUATE@
}

pkm_X_status pkm_X_set_constants(pkm_X_values *v, const pkm_X_constants *c)
{
    pkm_X_values trial;
    pkm_X_status st;
    if (!v || !c) return PKM_X_INVALID_ARGUMENT;
    trial = *v;
    trial.constants = *c;
    pkm_X_evaluate_definition(&trial);
    st = pkm_X_values_update(&trial);
    if (st == PKM_X_OK) *v = trial;
    return st;
}

pkm_X_status pkm_X_set_constant(pkm_X_values *v, int index, double value)
{
    pkm_X_constants c;
    if (!v) return PKM_X_INVALID_ARGUMENT;
    c = v->constants;
    (void)value;
    switch (index) {
@SET_CONSTANT_CASES@
    default: return PKM_X_INVALID_ARGUMENT;
    }
    return pkm_X_set_constants(v, &c);
}

pkm_X_status pkm_X_set_payload(pkm_X_values *v, double mass, const double com[3], const double inertia[6])
{
    pkm_X_values trial;
    pkm_X_status st;
    int k;
    if (!v || !com || !inertia) return PKM_X_INVALID_ARGUMENT;
    trial = *v;
    trial.payload.mass = mass;
    for (k = 0; k < 3; k++) trial.payload.com[k] = com[k];
    for (k = 0; k < 6; k++) trial.payload.inertia[k] = inertia[k];
    st = pkm_X_values_update(&trial);
    if (st == PKM_X_OK) *v = trial;
    return st;
}

pkm_X_status pkm_X_set_gravity(pkm_X_values *v, const double gravity[3])
{
    pkm_X_values trial;
    pkm_X_status st;
    if (!v || !gravity) return PKM_X_INVALID_ARGUMENT;
    trial = *v;
    trial.gravity[0] = gravity[0]; trial.gravity[1] = gravity[1]; trial.gravity[2] = gravity[2];
    st = pkm_X_values_update(&trial);
    if (st == PKM_X_OK) *v = trial;
    return st;
}

/* ---- workspace ---- */
pkm_X_status pkm_X_workspace_init(pkm_X_workspace *ws, const pkm_X_values *v)
{
    if (!ws || !v) return PKM_X_INVALID_ARGUMENT;
    ws->initialised = 0;
    if (!v->ready) return PKM_X_INVALID_VALUES;
    memcpy(ws->q_home, v->packed_geometry + G_HOME, sizeof ws->q_home);
    memcpy(ws->q, ws->q_home, sizeof ws->q);
    ws->initialised = 1;
    return PKM_X_OK;
}

void pkm_X_workspace_reset(pkm_X_workspace *ws)
{
    if (ws && ws->initialised) memcpy(ws->q, ws->q_home, sizeof ws->q);
}

/* ---- evaluation ---- */
static const int pkm_X_lin_free[3] = {@LIN_FREE@};
static const int pkm_X_ang_free[3] = {@ANG_FREE@};

/* Checks (robot-definition.md) and the kernel's inputs: X = [R, v, w, a, dw], pos. */
static pkm_X_status pkm_X_prepare(const pkm_X_values *v, const pkm_X_workspace *ws, const pkm_X_state *s,
                                  double *X, double *pos)
{
    const pkm_X_options *o;
    const double *motion[4];
    double x, y, z, w, norm, dev = 0.0;
    int i, k;
    if (!v || !ws || !s) return PKM_X_INVALID_ARGUMENT;
    if (!v->ready) return PKM_X_INVALID_VALUES;
    if (ws->initialised != 1) return PKM_X_NOT_INITIALISED;
    if (!pkm_X_finite(s->position, 3) || !pkm_X_finite(s->quaternion, 4) || !pkm_X_finite(s->linear_velocity, 12))
        return PKM_X_NONFINITE_INPUT;
    o = &v->options;
    norm = sqrt(s->quaternion[0] * s->quaternion[0] + s->quaternion[1] * s->quaternion[1]
                + s->quaternion[2] * s->quaternion[2] + s->quaternion[3] * s->quaternion[3]);
    if (!(fabs(norm - 1.0) <= o->quaternion_tolerance)) return PKM_X_BAD_QUATERNION;
    x = s->quaternion[0] / norm; y = s->quaternion[1] / norm; z = s->quaternion[2] / norm; w = s->quaternion[3] / norm;
    X[0] = 1 - 2 * (y * y + z * z); X[1] = 2 * (x * y - z * w); X[2] = 2 * (x * z + y * w);
    X[3] = 2 * (x * y + z * w); X[4] = 1 - 2 * (x * x + z * z); X[5] = 2 * (y * z - x * w);
    X[6] = 2 * (x * z - y * w); X[7] = 2 * (y * z + x * w); X[8] = 1 - 2 * (x * x + y * y);
    motion[0] = s->linear_velocity; motion[1] = s->angular_velocity;
    motion[2] = s->linear_acceleration; motion[3] = s->angular_acceleration;
    for (i = 0; i < 3; i++) {
        pos[i] = s->position[i];
        if (!pkm_X_lin_free[i] && fabs(pos[i] - v->home_position[i]) > o->dof_tolerance) return PKM_X_DOF_VIOLATION;
    }
    for (k = 0; k < 4; k++)
        for (i = 0; i < 3; i++) {
            const int free_axis = k % 2 == 0 ? pkm_X_lin_free[i] : pkm_X_ang_free[i];
            X[9 + 3 * k + i] = motion[k][i];
            if (!free_axis && fabs(motion[k][i]) > o->dof_tolerance) return PKM_X_DOF_VIOLATION;
        }
    if (!pkm_X_ang_free[0] || !pkm_X_ang_free[1] || !pkm_X_ang_free[2]) {   /* R about free axes only */
        static const double eye[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
        const int first = pkm_X_ang_free[2] ? 6 : 0;
        for (i = first; i < 9; i++) if (fabs(X[i] - eye[i]) > dev) dev = fabs(X[i] - eye[i]);
        if (dev > o->dof_tolerance) return PKM_X_DOF_VIOLATION;
    }
    return PKM_X_OK;
}

pkm_X_status pkm_X_inverse_dynamics(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    pkm_X_result *r)
{
    double X[21], pos[3], out[NOUT], info[NINFO] = {-1.0, 0.0, -1.0, 0.0, 0.0};
    const double *qd, *qdd, *jac, *q;
    int st, i;
    if (!r) return PKM_X_INVALID_ARGUMENT;
    r->failed_leg = -1; r->detail = 0.0; r->ik_evaluations = 0; r->failed_joint = -1; r->bound = 0.0;
    st = pkm_X_prepare(v, ws, s, X, pos);
    if (st) return (pkm_X_status)st;
    st = pkm_core_evaluate(X, pos, ws->q, v->packed_parameters, v->packed_geometry, v->packed_options, out, info);
    r->failed_leg = (int)info[0]; r->detail = info[1]; r->ik_evaluations = (int)info[4];
    r->failed_joint = (int)info[2]; r->bound = info[3];
    if (st) return (pkm_X_status)st;
    qd = out + 4 * DOF; qdd = qd + NLEGS * NT; jac = qdd + NLEGS * NT; q = jac + DOF * DOF;
    memcpy(r->actuator_efforts, out, sizeof r->actuator_efforts);
    memcpy(r->platform_wrench, out + 3 * DOF, sizeof r->platform_wrench);
    memcpy(r->leg_joint_velocities, qd, sizeof r->leg_joint_velocities);
    memcpy(r->leg_joint_accelerations, qdd, sizeof r->leg_joint_accelerations);
    memcpy(r->inverse_jacobian, jac, sizeof r->inverse_jacobian);
    memcpy(r->leg_joint_positions, q, sizeof r->leg_joint_positions);
    for (i = 0; i < NLEGS; i++) {
        r->actuator_positions[i] = out[DOF + i];
        r->actuator_velocities[i] = out[2 * DOF + i];
        r->actuator_accelerations[i] = qdd[i * NT + ACTIVE[i]];
    }
    return PKM_X_OK;
}

/* IK from the warm start for the pose of s (the warm start advances on success); bi gets the legs'
   B^-1 (NLEGS*NT*NT, what inverse_jacobian takes). */
static pkm_X_status pkm_X_solve(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s, double *X,
                                double *qq, double *bi)
{
    double pos[3], info[NINFO] = {-1.0, 0.0, -1.0, 0.0, 0.0};
    int st = pkm_X_prepare(v, ws, s, X, pos);
    if (st) return (pkm_X_status)st;
    memcpy(qq, ws->q, sizeof ws->q);
    st = pkm_core_solve_legs(X, pos, qq, v->packed_parameters, v->packed_geometry, v->packed_options, info, bi);
    if (st) return (pkm_X_status)st;
    memcpy(ws->q, qq, sizeof ws->q);
    return PKM_X_OK;
}

pkm_X_status pkm_X_dynamics_terms(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                  double *mass_matrix, double *coriolis, double *gravity)
{
    double X[21], qq[NLEGS * NT], bi[NLEGS * NT * NT], out[DOF * DOF + 2 * DOF];
    int st, k;
    if (!mass_matrix || !coriolis || !gravity) return PKM_X_INVALID_ARGUMENT;
    st = pkm_X_solve(v, ws, s, X, qq, bi);
    if (st) return (pkm_X_status)st;
    for (k = 15; k < 21; k++) X[k] = 0.0;
    dynamics_terms(X, qq, v->packed_parameters, out);
    if (!pkm_X_finite(out, DOF * DOF + 2 * DOF)) return PKM_X_NONFINITE_RESULT;
    memcpy(mass_matrix, out, sizeof(double) * DOF * DOF);
    memcpy(coriolis, out + DOF * DOF, sizeof(double) * DOF);
    memcpy(gravity, out + DOF * DOF + DOF, sizeof(double) * DOF);
    return PKM_X_OK;
}

pkm_X_status pkm_X_regressor(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s, double *y)
{
    double X[21], qq[NLEGS * NT], bi[NLEGS * NT * NT];
    int st;
    if (!y) return PKM_X_INVALID_ARGUMENT;
    st = pkm_X_solve(v, ws, s, X, qq, bi);
    if (st) return (pkm_X_status)st;
    regressor(X, qq, v->packed_parameters, y);
    return pkm_X_finite(y, DOF * PKM_X_N_REGRESSOR) ? PKM_X_OK : PKM_X_NONFINITE_RESULT;
}

pkm_X_status pkm_X_inverse_jacobian(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    double *jacobian)
{
    double X[21], qq[NLEGS * NT], bi[NLEGS * NT * NT], jinv[DOF * DOF], info[NINFO] = {-1.0, 0.0, -1.0, 0.0, 0.0};
    int st;
    if (!jacobian) return PKM_X_INVALID_ARGUMENT;
    st = pkm_X_solve(v, ws, s, X, qq, bi);
    if (st) return (pkm_X_status)st;
    st = pkm_core_jacobian(X, qq, bi, v->packed_parameters, v->packed_options, jacobian, jinv, info);
    return (pkm_X_status)st;
}

/* Forward dynamics at the pose and twist of s (its accelerations are ignored): the platform
   accelerations accel = s'' (DOF, free rows of [a; dw], frame 0) under the actuator efforts tau_a
   (N*m / N, leg order) and an optional external wrench w_ext (DOF free rows of [F; M about the
   origin of P], frame 0; NULL = none), from Job 2018 eq. 3.49 solved for s'' with
   tau_s = J_s^qa^T tau_a (eq. 3.53):  M s'' = J^T tau_a + w_ext - c - g.  M is symmetric positive
   definite: Cholesky. The same checks as pkm_X_inverse_dynamics; the warm start advances only on
   success. */
pkm_X_status pkm_X_forward_dynamics(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                    const double *tau_a, const double *w_ext, double *accel)
{
    double m[DOF * DOF], c[DOF], g[DOF], jac[DOF * DOF], rhs[DOF];
    pkm_X_workspace trial;
    int st, i, j, k;
    if (!v || !ws || !s || !tau_a || !accel) return PKM_X_INVALID_ARGUMENT;
    if (!pkm_X_finite(tau_a, DOF) || (w_ext && !pkm_X_finite(w_ext, DOF))) return PKM_X_NONFINITE_INPUT;
    trial = *ws;
    st = pkm_X_inverse_jacobian(v, &trial, s, jac);
    if (st) return (pkm_X_status)st;
    st = pkm_X_dynamics_terms(v, &trial, s, m, c, g);
    if (st) return (pkm_X_status)st;
    for (i = 0; i < DOF; i++) {
        double f = (w_ext ? w_ext[i] : 0.0) - c[i] - g[i];
        for (k = 0; k < DOF; k++) f += jac[k * DOF + i] * tau_a[k];
        rhs[i] = f;
    }
    for (j = 0; j < DOF; j++) {            /* M = L L^T, L in the lower triangle of m */
        double d = m[j * DOF + j];
        for (k = 0; k < j; k++) d -= m[j * DOF + k] * m[j * DOF + k];
        if (!(d > 0.0)) return PKM_X_NONFINITE_RESULT;
        m[j * DOF + j] = sqrt(d);
        for (i = j + 1; i < DOF; i++) {
            double t = m[i * DOF + j];
            for (k = 0; k < j; k++) t -= m[i * DOF + k] * m[j * DOF + k];
            m[i * DOF + j] = t / m[j * DOF + j];
        }
    }
    for (i = 0; i < DOF; i++) {            /* L y = rhs */
        double t = rhs[i];
        for (k = 0; k < i; k++) t -= m[i * DOF + k] * rhs[k];
        rhs[i] = t / m[i * DOF + i];
    }
    for (i = DOF - 1; i >= 0; i--) {       /* L^T s'' = y */
        double t = rhs[i];
        for (k = i + 1; k < DOF; k++) t -= m[k * DOF + i] * rhs[k];
        rhs[i] = t / m[i * DOF + i];
    }
    if (!pkm_X_finite(rhs, DOF)) return PKM_X_NONFINITE_RESULT;
    memcpy(accel, rhs, sizeof rhs);
    *ws = trial;
    return PKM_X_OK;
}

const char *pkm_X_status_name(pkm_X_status status)
{
    static const char *const names[] = {"OK", "IK_NOT_CONVERGED", "OFF_MOTION_SPACE", "LEG_SINGULAR",
        "PARALLEL_SINGULAR", "NONFINITE_RESULT", "OTHER_ASSEMBLY_MODE", "OUTSIDE_JOINT_LIMITS", "NONFINITE_INPUT", "BAD_QUATERNION", "DOF_VIOLATION",
        "INVALID_ARGUMENT", "INVALID_VALUES", "NOT_INITIALISED"};
    return (int)status >= 0 && (int)status < 14 ? names[status] : "UNKNOWN";
}

const char *pkm_X_status_string(pkm_X_status status)
{
    static const char *const text[] = {"ok",
        "inverse kinematics did not converge: pose outside the workspace or at a leg singularity",
        "the coupling point cannot reach the pose (residual in a direction the leg cannot move)",
        "leg Jacobian is singular or ill-conditioned",
        "inverse Jacobian J_s^qa is singular or ill-conditioned: parallel singularity",
        "the model produced a non-finite result",
        "the pose is reachable only in another assembly mode than the one of ik_seed at home",
        "outside the workspace: a leg joint is outside its limits",
        "the state contains NaN or inf",
        "quaternion is not a unit quaternion",
        "the state moves in a direction that is not a platform DOF",
        "invalid argument (NULL pointer or index out of range)",
        "invalid values (non-finite, mass <= 0, or not updated)",
        "workspace not initialised (call pkm_X_workspace_init)"};
    return (int)status >= 0 && (int)status < 14 ? text[status] : "unknown status";
}
"""
