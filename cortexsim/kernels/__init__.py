"""Taichi kernels shared by every model in cortexsim and by the robot.

Kernels are compiled per *structure* (dimension D, which input dimensions are
periodic and with what period, sheet topology, execution mode) by small
factories that cache them, so that these choices are compile-time constants
and the inner loops unroll.  All state lives in Taichi ndarrays owned by the
models; kernels never keep hidden state.

Execution modes (see docs/architecture.md, "Kernel design"):

``serial``
    One launch runs a whole chunk of online steps in one thread.  No launch
    or synchronisation overhead per step: fastest on CPUs, where a
    parallel offload costs tens of microseconds.
``parallel``
    One launch still runs a chunk of steps (statically unrolled), but each
    step is a sequence of parallel loops over units: a blocked arg-min
    reduction for the winner, then the update of all units.  Fastest on GPUs
    and for very large sheets on many-core CPUs.

In both modes stimulus t+1 sees the weights after stimulus t (exact online
semantics).

Modules: ``blocks`` (the squared distance, the move toward a stimulus and the
arg-mins every kernel is built from), ``geometry`` (periodic differences),
``bmu`` (batched winner search), ``som`` (Kohonen), ``som_variants``
(hexagonal lattice, other neighbourhoods and metrics), ``sheet_lattice``
(their lattice distance and neighbourhoods), ``parallel_online`` (the SOM's
parallel mode), ``som_metrics``,
``som_batch`` (Kohonen's batch map), ``elastic_net``,
``neural_gas`` (online neural gas and the competitive Hebbian rule),
``select`` (its K-nearest selection), ``batch_neural_gas``, ``local_linear``
(local linear maps on a neural gas: the regressor's and LocalLinearMap's training), ``modes``.
"""

from .bmu import find_bmus
from .som import SomKernel, make_som_kernel
from .elastic_net import ElasticNetKernel, make_elastic_net_kernel
from .modes import resolve_mode
from .neural_gas import NeuralGasKernel, batch_neural_gas_epoch, make_neural_gas_kernel, ranks_needed

__all__ = [
    "find_bmus",
    "SomKernel",
    "make_som_kernel",
    "ElasticNetKernel",
    "make_elastic_net_kernel",
    "resolve_mode",
    "NeuralGasKernel",
    "make_neural_gas_kernel",
    "ranks_needed",
    "batch_neural_gas_epoch",
]
