"""Files in and out, by job: the results folder (:mod:`~synth.io.folder`), encoders (:mod:`~synth.io.encode`),
atomic files (:mod:`~synth.io.files`) and the readers of input files (:mod:`~synth.io.read`).

The names below are the ones the rest of synth uses; each lives in one of those modules.
"""

from synth.io.encode import csv_text, dumps_json, figure_png, jsonable, toml_text
from synth.io.files import atomic_write_bytes, atomic_write_json, atomic_write_text
from synth.io.folder import (
    MARKER,
    SAFE_FILE,
    SAFE_NAME,
    Output,
    check_name,
    is_synth_folder,
    prepare_output_dir,
    recover,
)
from synth.io.read import MAX_DATA_BYTES, read_numeric_csv, read_text_file

__all__ = [
    "MARKER",
    "MAX_DATA_BYTES",
    "SAFE_FILE",
    "SAFE_NAME",
    "Output",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "check_name",
    "csv_text",
    "dumps_json",
    "figure_png",
    "is_synth_folder",
    "jsonable",
    "prepare_output_dir",
    "read_numeric_csv",
    "read_text_file",
    "recover",
    "toml_text",
]
