"""Image helpers shared by the layers that read a demonstration's pixels (NumPy and OpenCV only): the
segmenter's hand features and the skills' grounding both find the table the same way."""

from robosubtask_vision.table import table_surface

__all__ = ["table_surface"]
