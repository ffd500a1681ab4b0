//! `place import --csv FILE`: particle lists from other generators.
//!
//! # Format
//!
//! Comma-separated (semicolons, tabs or blanks also work), `#` starts a comment line. An
//! optional header names the columns `x`, `y`, `z`, `d` (or `diameter`) and optionally
//! `kind`, in any order (other columns are ignored and reported); without a header the columns
//! are `x, y, z, d[, kind]`. Coordinates and diameters in mm, in the specimen frame (bounding
//! box from the origin).
//!
//! `kind` is `interior` (also `particle`, `aggregate`, or `3`; the default), or for a
//! surface node `vertex`/`edge`/`face` (`0`/`1`/`2`) or `surface` (classified by the faces it
//! lies on). Surface nodes must lie on the specimen surface; their diameter is ignored (0 in
//! the artifact). When the list has no surface nodes, they are generated as for `place`.

use ldpm_formats::particles::NodeKind;

use crate::error::{PlaceError, input};

/// One row of the list.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvRow {
    /// Line number in the file (1-based).
    pub line: usize,
    /// Centre, mm.
    pub x: [f64; 3],
    /// Diameter, mm.
    pub d: f64,
    /// Declared kind; `None` for a surface node of unspecified kind (`surface`).
    pub kind: Option<NodeKind>,
}

/// A parsed list.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvData {
    /// Rows in file order.
    pub rows: Vec<CsvRow>,
    /// Header columns that were ignored.
    pub ignored_columns: Vec<String>,
    /// xxh3 checksum of the file bytes (recorded in the provenance).
    pub checksum: u64,
}

impl CsvData {
    /// Smallest and largest particle (interior) diameters, if any.
    pub fn diameter_range(&self) -> Option<(f64, f64)> {
        let mut it = self
            .rows
            .iter()
            .filter(|r| r.kind == Some(NodeKind::Interior))
            .map(|r| r.d);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), d| (lo.min(d), hi.max(d))))
    }
}

fn parse_kind(s: &str) -> Option<Option<NodeKind>> {
    Some(match s.trim().to_ascii_lowercase().as_str() {
        "" | "interior" | "particle" | "aggregate" | "3" => Some(NodeKind::Interior),
        "vertex" | "0" => Some(NodeKind::Vertex),
        "edge" | "1" => Some(NodeKind::Edge),
        "face" | "2" => Some(NodeKind::Face),
        "surface" => None,
        _ => return None,
    })
}

fn split(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else if line.contains(';') {
        line.split(';').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parses a particle list; `name` (the file name) is used in error messages.
pub fn parse_csv(text: &str, name: &str) -> Result<CsvData, PlaceError> {
    let mut cols: Option<[Option<usize>; 5]> = None; // x, y, z, d, kind
    let mut ignored = Vec::new();
    let mut rows = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields = split(line);
        if cols.is_none() {
            let numeric = fields.first().is_some_and(|f| f.parse::<f64>().is_ok());
            if !numeric {
                let mut c = [None; 5];
                for (k, f) in fields.iter().enumerate() {
                    let slot = match f.to_ascii_lowercase().trim_matches('"') {
                        "x" => 0,
                        "y" => 1,
                        "z" => 2,
                        "d" | "diameter" => 3,
                        "kind" | "type" => 4,
                        other => {
                            ignored.push(other.to_string());
                            continue;
                        }
                    };
                    c[slot] = Some(k);
                }
                if let Some(m) = ["x", "y", "z", "d"]
                    .iter()
                    .zip(&c)
                    .find(|(_, v)| v.is_none())
                {
                    return Err(input(format!(
                        "{name}: line {}: the header has no column '{}'; the columns are x, y, z, d and optionally kind",
                        i + 1,
                        m.0
                    )));
                }
                cols = Some(c);
                continue;
            }
            cols = Some([
                Some(0),
                Some(1),
                Some(2),
                Some(3),
                (fields.len() > 4).then_some(4),
            ]);
        }
        let c = cols.expect("set above");
        let get = |slot: usize, what: &str| -> Result<f64, PlaceError> {
            let k = c[slot].expect("numeric columns are present");
            let f = fields.get(k).ok_or_else(|| {
                input(format!(
                    "{name}: line {}: {} columns, no value for {what}",
                    i + 1,
                    fields.len()
                ))
            })?;
            let v: f64 = f.parse().map_err(|_| {
                input(format!(
                    "{name}: line {}: {what} = '{f}' is not a number",
                    i + 1
                ))
            })?;
            if !v.is_finite() {
                return Err(input(format!(
                    "{name}: line {}: {what} = {v} is not finite",
                    i + 1
                )));
            }
            Ok(v)
        };
        let x = [get(0, "x")?, get(1, "y")?, get(2, "z")?];
        let d = get(3, "d")?;
        let kind = match c[4].and_then(|k| fields.get(k)) {
            None => Some(NodeKind::Interior),
            Some(s) => parse_kind(s).ok_or_else(|| {
                input(format!(
                    "{name}: line {}: kind = '{s}' is not one of interior, vertex, edge, face, surface",
                    i + 1
                ))
            })?,
        };
        if kind == Some(NodeKind::Interior) && d <= 0.0 {
            return Err(input(format!(
                "{name}: line {}: a particle needs a positive diameter, d = {d}",
                i + 1
            )));
        }
        rows.push(CsvRow {
            line: i + 1,
            x,
            d,
            kind,
        });
    }
    if !rows.iter().any(|r| r.kind == Some(NodeKind::Interior)) {
        return Err(input(format!(
            "{name}: no particles (rows with kind interior and d > 0) in the file"
        )));
    }
    Ok(CsvData {
        rows,
        ignored_columns: ignored,
        checksum: ldpm_formats::container::checksum(text.as_bytes()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_any_order_comments_and_kinds() {
        let t = "# from another code\nid,d,z,y,x,kind\n1,4.5,10,20,30,\n2,0,0,5,5,face\n3,8,50,50,50,particle\n4,0,0,0,0,surface\n";
        let c = parse_csv(t, "a.csv").unwrap();
        assert_eq!(c.rows.len(), 4);
        assert_eq!(c.rows[0].x, [30.0, 20.0, 10.0]);
        assert_eq!(c.rows[0].d, 4.5);
        assert_eq!(c.rows[0].kind, Some(NodeKind::Interior));
        assert_eq!(c.rows[1].kind, Some(NodeKind::Face));
        assert_eq!(c.rows[3].kind, None);
        assert_eq!(c.ignored_columns, ["id"]);
        assert_eq!(c.diameter_range(), Some((4.5, 8.0)));
    }

    #[test]
    fn headerless_and_whitespace() {
        let c = parse_csv("1 2 3 4\n5 6 7 8 interior\n", "b.txt").unwrap();
        assert_eq!(c.rows[1].x, [5.0, 6.0, 7.0]);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let e = parse_csv("x,y,z,d\n1,2,abc,4\n", "c.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.csv: line 2") && e.contains("z = 'abc'"),
            "{e}"
        );
        let e = parse_csv("x,y,d\n1,2,3\n", "c.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column 'z'"), "{e}");
        let e = parse_csv("1,2,3,-4\n", "c.csv").unwrap_err().to_string();
        assert!(e.contains("positive diameter"), "{e}");
        let e = parse_csv("1,2,3,4,blob\n", "c.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("kind = 'blob'"), "{e}");
        assert!(parse_csv("# nothing\n", "c.csv").is_err());
    }
}
