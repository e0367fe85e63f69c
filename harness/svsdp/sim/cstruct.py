"""numpy dtypes with the layout of the project's C structs (for logs)."""
import numpy as np

_KINDS = {"double": np.float64, "float": np.float32, "int": np.int32, "unsigned int": np.uint32,
          "long": np.int64, "int32_t": np.int32}


def dtype_of(ffi, ctype: str) -> np.dtype:
    """Structured dtype of a flat C struct of scalar fields (enum fields as int32)."""
    t = ffi.typeof(ctype)
    names, formats, offsets = [], [], []
    for name, field in t.fields:
        kind = field.type.kind
        cname = "int" if kind == "enum" else field.type.cname
        if cname not in _KINDS:
            raise TypeError(f"{ctype}.{name}: field type {cname} is not a scalar")
        names.append(name)
        formats.append(_KINDS[cname])
        offsets.append(field.offset)
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": ffi.sizeof(t)})


def to_record(ffi, cdata, dtype: np.dtype) -> np.void:
    """A copy of one C struct (a pointer or a struct field) as a numpy record."""
    if ffi.typeof(cdata).kind == "struct":
        cdata = ffi.addressof(cdata)
    return np.frombuffer(ffi.buffer(cdata), dtype=dtype, count=1)[0].copy()
