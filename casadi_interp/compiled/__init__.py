"""CasADi functions compiled to a shared library, cached on disk: the lifted NLP (``lift``),
the compiler (``compiler``), the manifest-verified cache (``cache``) and the build into it
(``build``). Below ``solvers`` (which run on the
compiled functions) and ``codegen`` (which writes the same C for users)."""

from .build import compiled_functions, compiled_library
from .cache import cache_dir, cache_info, cache_location, clear_cache, stats
from .lift import nlp_functions, write_c

__all__ = ["cache_dir", "cache_info", "cache_location", "clear_cache", "compiled_functions",
           "compiled_library", "nlp_functions", "stats", "write_c"]  # fmt: skip
