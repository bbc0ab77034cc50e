//! Rendered images out (8-bit PNG, linear PFM or OpenEXR), written atomically, and read back for `diff`.
