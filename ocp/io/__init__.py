"""Safe file output."""
from .atomic import atomic_write_bytes, atomic_write_text, check_output_dir, prepare_output_dir  # noqa: F401
