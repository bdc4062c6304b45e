"""Where the networks run: the CPU, a CUDA GPU or Apple's MPS.

``--device {auto,cpu,cuda,mps}`` on ``visgrasp run`` (or ``$VISGRASP_DEVICE`` for the book)
names it; ``auto`` picks CUDA, then MPS, then the CPU.  :func:`registry.run
<visgrasp_lite.registry.run>` makes it the run's device with :func:`using_device` and writes
:func:`describe` into the record.  Every model, batch and loss reaches the device through
:func:`to_device` (the training loop, the batched prediction, the grasp and fusion networks);
on the CPU it changes nothing, so CPU numbers stay what they were.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any, Iterator, Mapping

import torch

DEVICE_ENV = "VISGRASP_DEVICE"
CHOICES = ("auto", "cpu", "cuda", "mps")
_current: list[torch.device] = [torch.device("cpu")]


def _mps_available() -> bool:
    mps = getattr(torch.backends, "mps", None)
    return bool(mps is not None and mps.is_available())


def resolve_device(name: str | None = None) -> torch.device:
    """The device ``name`` means (None: ``$VISGRASP_DEVICE``, else ``auto``).  Asking for a
    device this machine does not have is an error that says what it has."""
    name = (name or os.environ.get(DEVICE_ENV) or "auto").strip().lower()
    if name.split(":")[0] not in CHOICES:
        raise ValueError(f"device {name!r}: choose one of {', '.join(CHOICES)} (cuda:N for one of several GPUs)")
    if name == "auto":
        if torch.cuda.is_available():
            return torch.device("cuda")
        return torch.device("mps") if _mps_available() else torch.device("cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"device {name!r}: this machine's torch sees no CUDA GPU (use --device cpu or auto)")
    if name == "mps" and not _mps_available():
        raise ValueError("device 'mps': this machine's torch has no MPS backend (use --device cpu or auto)")
    return torch.device(name)


def current_device() -> torch.device:
    """The device of the run in progress (the CPU outside a run)."""
    return _current[-1]


@contextlib.contextmanager
def using_device(device: str | torch.device | None) -> Iterator[torch.device]:
    """Run the block with ``device`` as the current device (a name is resolved first)."""
    dev = device if isinstance(device, torch.device) else resolve_device(device)
    _current.append(dev)
    try:
        yield dev
    finally:
        _current.pop()


def to_device(x: Any, device: torch.device | None = None) -> Any:
    """``x`` (a module, a tensor, or a tuple / list / dict of them) on ``device`` (default: the
    current one); anything else is returned as it is.  On the CPU tensors are not copied."""
    dev = device or current_device()
    if isinstance(x, (torch.Tensor, torch.nn.Module)):
        return x.to(dev)
    if isinstance(x, (tuple, list)):
        return type(x)(to_device(v, dev) for v in x)
    if isinstance(x, dict):
        return {k: to_device(v, dev) for k, v in x.items()}
    return x


def describe(device: torch.device | None = None) -> dict[str, str]:
    """The device's type and its name (the GPU's model, or the CPU's), for the record; on the
    CPU also :func:`cpu_facts`' kernels, since the numbers move with them."""
    dev = device or current_device()
    if dev.type == "cuda":
        return {"device": str(dev), "name": torch.cuda.get_device_name(dev)}
    if dev.type == "mps":
        return {"device": "mps", "name": "Apple MPS"}
    return {"device": "cpu", **cpu_facts()}


def cpu_facts() -> dict[str, str]:
    """What a CPU's numbers depend on besides the code, the data and the thread count: the CPU's
    model (with its family and model numbers on Linux), the instruction set torch's kernels run
    on (``torch_isa``: DEFAULT, AVX2, AVX512, ...) and the kernel numpy's OpenBLAS chose
    (``blas``).  The same code and data trained on another of these has given other numbers (the
    README's caching paragraph); the synthetic data do not depend on them."""
    import platform

    facts = {"name": _cpu_model() or platform.processor() or platform.machine() or "cpu"}
    capability = getattr(torch.backends.cpu, "get_cpu_capability", None)
    if capability is not None:
        facts["torch_isa"] = str(capability())
    try:
        from threadpoolctl import threadpool_info

        def numpys(path: str) -> bool:  # numpy.libs/ (Linux, Windows wheels) or numpy/.dylibs/ (macOS)
            folder = Path(path).parent
            return folder.name == "numpy.libs" or folder.parent.name == "numpy"

        # numpy's own OpenBLAS (scipy loads another copy, listed first when it was imported first)
        blas = [i for i in threadpool_info() if i.get("user_api") == "blas" and numpys(str(i.get("filepath", "")))]
    except Exception:  # threadpoolctl cannot read a library: the record goes without
        blas = []
    if blas:
        facts["blas"] = " ".join(str(v) for v in (blas[0].get("internal_api"), blas[0].get("architecture")) if v)
    return facts


def cpu_kernels(device: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The kernels a CPU record's ``device`` names (torch's instruction set and OpenBLAS's kernel,
    those of this process when ``device`` is None), or {} for a GPU record or one that names none
    (records made before stop 50): what decides whether a CPU's numbers can match another's."""
    device = {"device": "cpu", **cpu_facts()} if device is None else device
    if device.get("device", "cpu") != "cpu" or not device.get("torch_isa"):
        return {}
    return {k: device.get(k) for k in ("torch_isa", "blas")}


def _cpu_model() -> str | None:
    """The first CPU's model name, family and model from ``/proc/cpuinfo`` (None elsewhere)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            text = f.read(65536)
    except OSError:
        return None
    fields: dict[str, str] = {}
    for line in text.split("\n\n")[0].splitlines():
        key, sep, value = line.partition(":")
        if sep:
            fields.setdefault(key.strip(), value.strip())
    name = fields.get("model name")
    if not name:
        return None
    if "cpu family" in fields and "model" in fields:
        name += f" (family {fields['cpu family']}, model {fields['model']})"
    return name
