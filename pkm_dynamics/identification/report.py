"""The identification report: parameter table with σ, residuals per actuator, a plot."""

from pkm_dynamics.identification import regression as reg


def parameter_table(result, cad):
    """Lines: name, identified value, σ, relative σ, the definition's (CAD) value."""
    est = result.estimate
    consistent = result.consistent or {}
    head = f"{'parameter':<22} {'identified':>12} {'sigma':>10} {'sigma %':>8} {'CAD':>12}"
    lines = [head + (f" {'consistent':>12}" if consistent else "")]
    for name, value, sigma, rel in zip(est.names, est.values, est.sigma, est.relative_sigma):
        note = " (dropped: not essential)" if name in est.dropped else ""
        if name in est.silent:
            value, note = cad.get(name, 0.0), " (no effect on the efforts under this gravity: CAD value kept)"
        row = f"{name:<22} {value:12.5g} {sigma:10.3g} {rel:8.2f} {cad.get(name, 0.0):12.5g}"
        lines.append(row + (f" {consistent.get(name, value):12.5g}" if consistent else "") + note)
    return lines


def residual_lines(result, actuators):
    """Relative RMS of the efforts per actuator: identified values and CAD values, per log."""
    lines = [f"{'log':<40} {'values':<10} " + " ".join(f"{a:>10}" for a in actuators)]
    kinds = {id(p): "training" for p in result.training}
    for part in result.training + result.validation:
        ident, cad = result.residuals[part.path]
        tag = kinds.get(id(part), "validation")
        for label, rms in (("identified", ident), ("CAD", cad)):
            lines.append(f"{_short(part.path) + ' (' + tag + ')':<40} {label:<10} "
                         + " ".join(f"{100 * v:9.2f}%" for v in rms))
    return lines


def _short(path, width=28):
    return path if len(path) <= width else "…" + path[-(width - 1):]


def plot_report(result, out):
    """Measured vs predicted efforts and residuals of the first validation log (or training log) as a PNG."""
    import matplotlib   # matplotlib: only when a picture is drawn

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt   # matplotlib: only when a picture is drawn

    part = (result.validation or result.training)[0]
    predicted = reg.predicted_efforts(part.stacked, result.estimate)
    n = part.efforts.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.8 * n + 1), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(part.t, part.efforts[:, i], lw=1.0, label="measured (filtered)")
        ax.plot(part.t, predicted[:, i], lw=1.0, ls="--", label="identified")
        ax.plot(part.t, part.stacked.efforts[:, i], lw=0.8, alpha=0.6, label="CAD")
        ax.plot(part.t, part.efforts[:, i] - predicted[:, i], lw=0.8, label="residual")
        ax.set_ylabel(f"τ{i + 1}")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(f"{result.model_name}: {_short(part.path, 60)}")
    fig.tight_layout()
    try:
        fig.savefig(out, dpi=90, format="png")
    finally:
        plt.close(fig)
    return out
