//! Where a field sits in a RON text: semantic errors found after parsing name a field path
//! (`pieces[0].kind.HexLayer.diameter`); [`FieldMap`] maps the path back to a line and column,
//! so every error can point into the file the user wrote. It is `entrain-base`'s, shared by
//! every crate that reads RON.

pub use entrain_base::ron::FieldMap;
