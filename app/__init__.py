"""Installed as flipflow.app (pyproject.toml maps this folder there); never imported as a top-level `app`."""

if not __name__.startswith("flipflow."):  # a second copy under another name (numba caches, pickles) would break
    raise ImportError(f"import flipflow.app, not {__name__}: this folder is the package flipflow.app "
                      "(install the checkout with pip install -e .)")
