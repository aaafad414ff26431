"""From an eye-tracker recording to muscle force histories (``eye-alloc recording``; docs/recording.md).

* :mod:`.recording` — :class:`Recording` (samples in the tracker's convention), pixel → degree conversions,
  the eye's sign convention;
* readers, one per format: :mod:`.asc` (EyeLink text export), :mod:`.edf` (EyeLink binary, optional
  ``eyelinkio``), :mod:`.table` (CSV/TSV/Parquet); :func:`read_recording` picks one;
* processing: :mod:`.segments` (gaps and blinks, never interpolated across), :mod:`.kinematics` (zero-phase
  differentiation, Listing's law → ω, α), :mod:`.loads` (torque components), :mod:`.allocation` (the one
  allocation call site), :mod:`.saccades`, :mod:`.validation` (measured tensions, verdicts);
* :func:`process_recording` runs it all and returns a :class:`RecordingResult`; :mod:`.outputs` and
  :mod:`.plots` write it.

Units: s, deg (rad where named), N·mm, N; head frame (+x elevation, +y extorsion, +z adduction for a
right eye). The head is assumed fixed.
"""

from .._errors import RecordingError
from .cost import recording_cost
from .kinematics import FILTERS, FilterOptions
from .pipeline import FORMATS, HEAD_FIXED, RecordingResult, process_recording, read_recording
from .recording import EYES, Recording, anatomical_angles, pixels_to_degrees, resolution_to_degrees
from .segments import REASONS
from .validation import VERDICTS

__all__ = [
    "EYES",
    "FILTERS",
    "FORMATS",
    "FilterOptions",
    "HEAD_FIXED",
    "REASONS",
    "Recording",
    "RecordingError",
    "RecordingResult",
    "VERDICTS",
    "anatomical_angles",
    "pixels_to_degrees",
    "process_recording",
    "read_recording",
    "recording_cost",
    "resolution_to_degrees",
]
