//! A scan as a reader returns it: its heights (metres, point (i, j) at (i·dx, j·dy)) and what
//! the file says about itself. Every format's reader gives one; [`crate::surface::spec`]
//! meshes it.

use crate::surface::height_grid::HeightGrid;
use crate::surface::scan_info::ScanInfo;

/// A scan as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    pub grid: HeightGrid,
    pub info: ScanInfo,
}
