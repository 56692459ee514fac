"""Persistence of fitted estimators: pickle, copy, joblib, and ``.npz`` files.

Taichi arrays cannot be pickled.  :class:`Persistent` pickles a model's
device arrays (``_device_attrs``) as numpy arrays and drops its compiled
kernels (``_compiled_attrs``); an unpickled model rebuilds both on first use,
and so does a model whose arrays were parked in numpy when Taichi was
re-initialised on another arch (:func:`track_device_state`),
on whatever Taichi arch is initialised then (the model's ``arch`` if none is),
through the subclass's ``_allocate()``.  The numbers are the same on every
arch: the weights are float32 in numpy and on the device alike.

:meth:`Persistent.save` writes :meth:`get_state` and the parameters to an
``.npz`` file (written atomically, with provenance: class, versions, arch, as
the run folders' files); :meth:`Persistent.load` rebuilds the estimator.
"""

from __future__ import annotations

import importlib
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import atomic_save_npz, load_npz, versions

HOST_KEY = "_host_arrays"

# fitted models whose state is on the device now: parked in numpy when Taichi re-initialises
_on_device: "weakref.WeakSet[Persistent]" = weakref.WeakSet()


def track_device_state(model: "Persistent") -> None:
    """Call at the end of a model's ``_allocate``: its device arrays then survive a re-initialisation
    of Taichi on another arch (:func:`cortexsim.backend.init`), which frees every ndarray; they are
    copied to numpy just before and rebuilt on the new arch at the next use, as after unpickling."""
    _on_device.add(model)


def _park_all_on_host() -> None:
    for model in list(_on_device):
        model._park_on_host()


def _as_tuples(value: Any) -> Any:
    """JSON turns the parameters' tuples into lists; turn them back."""
    return tuple(_as_tuples(v) for v in value) if isinstance(value, list) else value


class Persistent:
    """Mixin: pickling of Taichi-backed state, and :meth:`save` / :meth:`load`."""

    _device_attrs: tuple[str, ...] = ()    # Taichi ndarrays, pickled as numpy
    _compiled_attrs: tuple[str, ...] = ()  # compiled kernels, rebuilt on first use

    def __getstate__(self) -> dict[str, Any]:
        state = dict(super().__getstate__())  # a copy: object's is the instance's own __dict__
        self._move_to_host(state)
        return state

    def _move_to_host(self, d: dict[str, Any]) -> None:
        """In the attribute dict d: the device arrays into numpy under HOST_KEY (with those not
        rebuilt yet since the last unpickling), the compiled kernels dropped."""
        host = dict(d.pop(HOST_KEY, {}))
        for name in self._device_attrs:
            arr = d.pop(name, None)
            if arr is not None:
                host[name] = arr.to_numpy()
        for name in self._compiled_attrs:
            d.pop(name, None)
        if host:
            d[HOST_KEY] = host

    def _park_on_host(self) -> None:
        """Before Taichi re-initialises: the state an unpickled model has, rebuilt by
        :meth:`_rebuild_device` on the new arch at first use."""
        self._move_to_host(self.__dict__)
        _on_device.discard(self)

    def __getattr__(self, name: str) -> Any:
        # Called only when normal lookup fails: a device array or kernel of an unpickled model.
        d = self.__dict__
        if HOST_KEY in d and name in type(self)._device_attrs + type(self)._compiled_attrs:
            self._rebuild_device()
            return d[name]
        attr = getattr(type(self), name, None)
        if isinstance(attr, property):  # the property raised AttributeError (e.g. NotFittedError): say so again
            return attr.fget(self)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def _rebuild_device(self) -> None:
        from ..backend import current_arch, ensure_init

        host = self.__dict__.pop(HOST_KEY)
        if current_arch() is None:
            ensure_init(self.arch)
        self._allocate()
        for name, arr in host.items():
            getattr(self, name).from_numpy(np.ascontiguousarray(arr))


    def _allocate(self) -> None:
        """Allocate the device arrays and compile the kernels (subclasses with device state)."""
        raise NotImplementedError

    # ------------------------------------------------------------ .npz files
    def save(self, path: str | Path) -> Path:
        """Write the fitted state (:meth:`get_state`) and the parameters to ``path``
        (``.npz``, atomically), with provenance: class, library versions, arch.  That is what
        prediction and continued training need; ``labels_`` and ``last_winners_`` are not kept
        (pickle keeps everything)."""
        from ..backend import current_arch

        state = self.get_state()  # refuses an unfitted model
        arrays = {f"state.{k}": np.asarray(v) for k, v in state.items() if isinstance(v, np.ndarray)}
        scalars = {k: v for k, v in state.items() if not isinstance(v, np.ndarray)}
        params = {}
        for k, v in self.get_params(deep=False).items():
            if isinstance(v, np.ndarray):
                arrays[f"param.{k}"] = v
            else:
                params[k] = v
        meta = {"class": f"{type(self).__module__}.{type(self).__qualname__}", "params": params,
                "state": scalars, "arch": current_arch(), "versions": versions()}
        return atomic_save_npz(path, meta=meta, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> "Persistent":
        """The estimator :meth:`save` wrote to ``path``; ``cls`` must be its class or a base of it."""
        arrays, meta = load_npz(path)
        module, _, name = str(meta.get("class", "")).rpartition(".")
        found = getattr(importlib.import_module(module), name, None) if module.startswith("cortexsim.") else None
        if not (isinstance(found, type) and issubclass(found, cls)):
            raise ConfigError("path", f"{path} holds a {meta.get('class')!r}, not a {cls.__name__}")
        params = {k: _as_tuples(v) for k, v in meta["params"].items()}
        params.update({k[len("param."):]: v for k, v in arrays.items() if k.startswith("param.")})
        state = dict(meta["state"])
        state.update({k[len("state."):]: v for k, v in arrays.items() if k.startswith("state.")})
        model = found(**params)
        model.set_state(state)
        return model


from ..backend import on_reinit as _on_reinit  # noqa: E402

_on_reinit(_park_all_on_host)
