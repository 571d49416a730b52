//! Summary tables printed at the end of a command.

use comfy_table::{Table, presets::UTF8_FULL_CONDENSED};

/// A two-column table of labels and values.
pub fn two_columns(rows: &[(&str, String)]) -> Table {
    let mut table = Table::new();
    table.load_preset(UTF8_FULL_CONDENSED);
    for (label, value) in rows {
        table.add_row(vec![label.to_string(), value.clone()]);
    }
    table
}

/// An empty table in the house style with these column headers.
pub fn table(header: &[&str]) -> Table {
    let mut table = Table::new();
    table.load_preset(UTF8_FULL_CONDENSED);
    table.set_header(header.to_vec());
    table
}

/// A ratio as a percentage with one decimal, or `n/a` when undefined.
pub fn percent(ratio: f64) -> String {
    if ratio.is_finite() {
        format!("{:.1}%", 100.0 * ratio)
    } else {
        "n/a".into()
    }
}
