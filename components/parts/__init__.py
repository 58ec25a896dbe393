"""The shipped physical parts, one module per component kind, and the registry of kinds.

Each module exports ``PARAMETERS`` (defaults, with their basis in its docstring and the docs),
``CACHED`` and ``make(parameters, name) -> Component`` (:mod:`components.parts.base`). A system file's
``model = "KIND"`` names a key of :data:`BUILTIN`; adding a kind is one module here and one line below.

    link_arm        steel link arm, two bushing eyes, knuckle load (thesis Fig 5.2)
    bushing         axisymmetric rubber bushing between rigid sleeves (thesis ch. 5)
    car_body        generic steel ladder-frame body with two mounts
    rim             parametric 16" × 7" wheels, the five rims of thesis Table 6.1
    tyre            point-contact tyre: six grounded springs
    cross_structure the seven-substructure test structure of thesis Fig 4.2 (sub1 … sub7)

``bushing3d`` (the 3D reference of the bushing) is a verification model, not a system part.
"""
from . import bushing, car_body, cross_structure, link_arm, rim, tyre

BUILTIN = {
    "link_arm": link_arm,
    "bushing": bushing,
    "car_body": car_body,
    "rim": rim,
    "tyre": tyre,
    "cross_structure": cross_structure,
}


from typing import Protocol, runtime_checkable  # noqa: E402


@runtime_checkable
class HasAcousticModel(Protocol):
    """A part module whose parts carry an acoustic model of their own (a body's cabin): a system file's
    ``ntf = "model"`` tabulates the receiver's NTFs from it."""

    def ntf_targets(self, parameters: dict, name: str) -> list[str]: ...

    def noise_transfer_functions(self, component, parameters: dict, f_hz, name: str): ...
