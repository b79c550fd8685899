//! Point-cloud readers and writers: PCD, PLY and XYZ/CSV text.
