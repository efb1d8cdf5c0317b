"""pkm_dynamics: symbolic inverse dynamics of parallel kinematic machines.

    from pkm_dynamics import load_model
    model = load_model('6UPS')
    r = model.inverse_dynamics(position, quaternion_xyzw, linear_velocity, angular_velocity,
                               linear_acceleration, angular_acceleration)

The runtime imports neither SymPy nor rclpy; SymPy is needed only to generate a model.
"""

__version__ = "0.1.0"

from .errors import (ArtifactError, DefinitionError, IKError, PkmDynamicsError,  # noqa: E402
                     SingularityError, StateError)


def load_model(robot, model_dir=None, fold_values=False, generate=True, **options):
    """Load the precompiled model of ``robot`` (name or YAML path), generating it on first use.

    Options: ``parameters`` (dynamics parameter form 1, 2 or 3 = base parameters; default 2),
    ``max_condition`` (singularity threshold), ``backend`` ('auto', 'c', 'python').
    """
    from .loader import load_model as _load

    return _load(robot, model_dir=model_dir, fold_values=fold_values, generate=generate, **options)


def __getattr__(name):
    if name == "simulate":     # pkm_dynamics.simulate(model, initial_state, effort_fn, duration, dt)
        import importlib

        return importlib.import_module(".simulate", __name__)   # a callable module (see simulate.py)
    raise AttributeError(f"module 'pkm_dynamics' has no attribute {name!r}")


__all__ = ["load_model", "PkmDynamicsError", "DefinitionError", "StateError", "IKError",
           "SingularityError", "ArtifactError", "__version__"]
