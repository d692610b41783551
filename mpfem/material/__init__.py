"""Materials: finite-strain von Mises plasticity (Hencky elasticity, exponential-map return)."""

from mpfem.material.flow_stress import flow_stress_kernel
from mpfem.material.kernels import (
    update_point,
    update_point_solid,
    update_points,
    update_points_solid,
)
from mpfem.material.laws import (
    FlowStressLaw,
    JohnsonCook,
    LinearHardening,
    MaterialParameterError,
    PerfectlyPlastic,
    PowerLaw,
)
from mpfem.material.update import (
    InvertedDeformationError,
    PointState,
    stress_update,
    stress_update_solid,
)

__all__ = [
    "FlowStressLaw",
    "InvertedDeformationError",
    "JohnsonCook",
    "LinearHardening",
    "MaterialParameterError",
    "PerfectlyPlastic",
    "PointState",
    "PowerLaw",
    "flow_stress_kernel",
    "stress_update",
    "stress_update_solid",
    "update_point",
    "update_point_solid",
    "update_points",
    "update_points_solid",
]
