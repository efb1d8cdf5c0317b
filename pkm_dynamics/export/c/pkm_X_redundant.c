/* ---- actuation redundancy: the API's part (the evaluator is pkm_redundant.c, above) ----
   J_s^qa has NA = PKM_X_N_ACTUATORS rows for DOF columns; the efforts are the solution of
   J^T tau_a = tau_s nearest a preload p in the norm of the actuator weights W (values.actuator_weights):
       tau_a = p + W^-1 J (J^T W^-1 J)^-1 (tau_s - J^T p),
   as pkm_dynamics/runtime/inverse_dynamics.py solve_efforts. */

/* J_s^qa (NA x DOF) at the solved legs (bi: their B^-1), with the evaluator's condition check of
   J and J+ = (J^T J)^-1 J^T (status PARALLEL_SINGULAR, info[1] the condition). */
static int pkm_X_redundant_jacobian(const pkm_X_values *v, const double *X, const double *qq, const double *bi,
                                    double *jac, double *info)
{
    static const double no_wrench[DOF] = {0.0};
    double tau[NA];
    inverse_jacobian(X, qq, bi, v->packed_parameters, jac);
    return pkm_red_efforts(jac, no_wrench, v->packed_geometry + G_WEIGHTS, v->packed_options[4], tau, info);
}

pkm_X_status pkm_X_inverse_dynamics_preload(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,
                                            const double *preload, pkm_X_result *r)
{
    double rhs[DOF], tau[NA], info[NINFO] = {-1.0, 0.0, -1.0, 0.0, 0.0};
    pkm_X_workspace trial;
    int i, k, st;
    if (!ws || !r) return PKM_X_INVALID_ARGUMENT;
    trial = *ws;
    st = pkm_X_inverse_dynamics(v, &trial, s, r);
    if (st) return (pkm_X_status)st;
    if (preload) {
        if (!pkm_X_finite(preload, NA)) return PKM_X_NONFINITE_INPUT;
        for (i = 0; i < DOF; i++) {     /* tau_s - J^T p */
            rhs[i] = r->platform_wrench[i];
            for (k = 0; k < NA; k++) rhs[i] -= r->inverse_jacobian[k][i] * preload[k];
        }
        st = pkm_red_efforts(&r->inverse_jacobian[0][0], rhs, v->packed_geometry + G_WEIGHTS, v->packed_options[4],
                             tau, info);
        r->detail = info[1];
        if (st) return (pkm_X_status)st;
        for (k = 0; k < NA; k++) r->actuator_efforts[k] = tau[k] + preload[k];
        if (!pkm_X_finite(r->actuator_efforts, NA)) return PKM_X_NONFINITE_RESULT;
    }
    *ws = trial;
    return PKM_X_OK;
}

pkm_X_status pkm_X_set_actuator_weights(pkm_X_values *v, const double weights[PKM_X_N_ACTUATORS])
{
    pkm_X_values trial;
    pkm_X_status st;
    if (!v || !weights) return PKM_X_INVALID_ARGUMENT;
    trial = *v;
    memcpy(trial.actuator_weights, weights, sizeof trial.actuator_weights);
    st = pkm_X_values_update(&trial);
    if (st == PKM_X_OK) *v = trial;
    return st;
}

