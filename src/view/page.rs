//! The mixer page: one self-contained HTML file, its script and style inline, shipped in the
//! binary (nothing is fetched from anywhere but this server's API).

/// The page.
pub const PAGE: &str = include_str!("page.html");
