"""Safe file output."""
from .atomic import atomic_write_text, atomic_write_bytes, prepare_output_dir  # noqa: F401
