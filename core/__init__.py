"""Installed as flipflow.core (pyproject.toml maps this folder there); never imported as a top-level `core`."""

if not __name__.startswith("flipflow."):  # a second copy under another name (numba caches, pickles) would break
    raise ImportError(f"import flipflow.core, not {__name__}: this folder is the package flipflow.core "
                      "(install the checkout with pip install -e .)")
