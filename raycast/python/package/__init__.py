"""vrquad: verify volume renderers by discretization error analysis (Etiene et al.).

Rules, rendering, known solutions, Algorithm 1 and the order fits of the C++ library; see
raycast/python/README.md for a tour and the conventions (units, image layout, scene schema).
"""
from ._core import (
    PolicyFacts,
    OrderFit,
    VerifyLevel,
    VerifyResult,
    VriResult,
    exact_image,
    expected_order,
    fit_order,
    fit_order_unknown_solution,
    integrate_vri,
    normalize_scene,
    parse_composition,
    render,
    rules,
    summations,
    transmittances,
    verify,
)

__all__ = [
    "PolicyFacts", "OrderFit", "VerifyLevel", "VerifyResult", "VriResult", "exact_image", "expected_order",
    "fit_order", "fit_order_unknown_solution", "integrate_vri", "normalize_scene", "parse_composition", "render",
    "rules", "summations", "transmittances", "verify",
]
