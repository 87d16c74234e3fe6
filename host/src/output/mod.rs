//! Rendering: everything vestib writes for people and for other tools (text tables as
//! SPSS lays them out, CSV, JSON, PNG/SVG plots, VTK files). The library modules
//! compute; these modules only format and write.

pub mod plot;
pub mod text_table;
