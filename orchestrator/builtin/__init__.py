"""The built-in units (two pythonfmu slaves, the standalone C damper): their sources, slave classes and
FMU build; and the example scenarios shipped with the package."""

from gearcosim.builtin.build import (
    CACHE_ENV,
    DEFAULT_OUT_DIR,
    build_all,
    build_fmu,
    builtin_fmu_path,
    fmu_cache_dir,
    source_hash,
)
from gearcosim.builtin.catalog import (
    BUILTIN_UNITS,
    FMU_SOURCES,
    SOURCES_ROOT,
    BuiltinError,
    FmuSource,
    is_fmu_only,
    load_slave_class,
)
from gearcosim.builtin.examples import EXAMPLES_DIR, ExamplesExist, copy_examples, example_files
from gearcosim.builtin.standalone import STANDALONE_FMUS, build_standalone

__all__ = [
    "BUILTIN_UNITS",
    "CACHE_ENV",
    "DEFAULT_OUT_DIR",
    "EXAMPLES_DIR",
    "FMU_SOURCES",
    "SOURCES_ROOT",
    "STANDALONE_FMUS",
    "BuiltinError",
    "ExamplesExist",
    "FmuSource",
    "build_all",
    "build_fmu",
    "build_standalone",
    "builtin_fmu_path",
    "copy_examples",
    "example_files",
    "fmu_cache_dir",
    "is_fmu_only",
    "load_slave_class",
    "source_hash",
]
