# Controller library (firmware-style, single precision). Filled by the controller issue.
