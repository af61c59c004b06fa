# Type stubs of the package vrquad (the extension vrquad._core), for editors and type checkers.
# Conventions are in each function's docstring and raycast/python/README.md.
import os
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

Scene = Union[Mapping[str, Any], str, os.PathLike]
ArrayFunction = Callable[[npt.NDArray[np.float64]], npt.ArrayLike]
TransferInput = Union[float, ArrayFunction, npt.ArrayLike]

class PolicyFacts:
    @property
    def name(self) -> str: ...
    order: float
    stochastic: bool
    exact_for_linear_scalar: bool
    exact_degree: int

rules: dict[str, PolicyFacts]
transmittances: dict[str, PolicyFacts]
summations: dict[str, PolicyFacts]

def parse_composition(composition: str) -> str: ...
def expected_order(composition: str, scalar_is_linear: bool = False) -> float: ...

class VriResult:
    @property
    def intensity(self) -> float: ...
    @property
    def transmittance(self) -> float: ...
    @property
    def optical_depth(self) -> float: ...
    @property
    def steps(self) -> int: ...
    passes: int
    evaluations: dict[str, int]

def integrate_vri(composition: str, length: float, n: int, *, scalar: Union[None, float, ArrayFunction, npt.ArrayLike] = None,
                  tau: TransferInput, color: TransferInput, seed: int = 0, stream: int = 0,
                  scalar_is_linear: Optional[bool] = None) -> VriResult: ...

def render(scene: Scene, base_dir: str = ".") -> npt.NDArray[np.float64]: ...
def exact_image(scene: Scene, base_dir: str = ".") -> npt.NDArray[np.float64]: ...
def normalize_scene(scene: Scene, base_dir: str = ".") -> dict[str, Any]: ...

class OrderFit:
    order: float
    log_intercept: float
    beta: float
    r_squared: float
    local_orders: list[float]
    levels: int

def fit_order(r: npt.ArrayLike, error: npt.ArrayLike) -> OrderFit: ...
def fit_order_unknown_solution(r: npt.ArrayLike, differences: npt.ArrayLike) -> OrderFit: ...

class VerifyLevel:
    r: float
    step: float
    width: int
    height: int
    error: float
    seconds: float
    @property
    def image(self) -> npt.NDArray[np.float64]: ...

class VerifyResult:
    @property
    def levels(self) -> list[VerifyLevel]: ...
    @property
    def fit(self) -> OrderFit: ...
    @property
    def fit_first(self) -> int: ...
    @property
    def fit_count(self) -> int: ...
    @property
    def over_seeds_order(self) -> Optional[tuple[float, float]]: ...
    @property
    def expected(self) -> float: ...
    @property
    def passed(self) -> bool: ...
    @property
    def verdict(self) -> str: ...
    @property
    def failure(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...

def verify(scene: Scene, refine: str = "step", *, levels: int = 8, reference: str = "exact", all_channels: bool = False,
           fit_window: int = 4, floor: float = 1e-12, tolerance: float = 0.1, expected: Optional[float] = None,
           seeds: int = 1, confidence: float = 0.99, base_dir: str = ".") -> VerifyResult: ...
