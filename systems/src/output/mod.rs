//! Output writers (VTK XML, EnSight 6) and atomic file writing, as plain functions on slices.
