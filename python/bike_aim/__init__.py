"""bike-aim for Python: the racebike's generated equations of motion on
NumPy arrays, batched over states (no Python loop), from the same
straight-line code the Rust crate ``generated`` compiles.

    import numpy as np, bike_aim
    m = bike_aim.Model(params={"m_C": 190.0})
    y = np.tile(m.static_pose(), (1000, 1))        # (n, 12)
    M = m.mass_matrix(y)                           # (n, 11, 11)

``simulate(track, laps, seed)`` races the built-in bike and returns a dict
of arrays. Errors are Python exceptions (ValueError, RuntimeError for a
race that stops) with the Rust messages.
"""

from ._bike_aim import Model, simulate

__all__ = ["Model", "simulate"]
