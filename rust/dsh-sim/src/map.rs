//! ARIA `.map` files: parsing into SI units (metres, radians), with line-numbered errors for
//! malformed input.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::geometry::{Aabb, Pose, Segment, Vec2};

/// Why a map could not be loaded. Parse errors carry the 1-based line number.
#[derive(Debug)]
pub enum MapError {
    /// The file could not be read.
    Io {
        /// The path that was being read.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is larger than [`MAX_MAP_BYTES`].
    TooLarge {
        /// The path that was being read.
        path: PathBuf,
        /// Its size in bytes.
        bytes: u64,
    },
    /// The first non-blank line is not `2D-Map` (or a `2D-Map-Ex` variant).
    BadIntro {
        /// Line number.
        line: usize,
    },
    /// A field that must be a number is not one, or is not finite, or exceeds [`MAX_MAGNITUDE`].
    BadNumber {
        /// Line number.
        line: usize,
        /// The offending text.
        text: String,
    },
    /// A record has the wrong number of fields.
    FieldCount {
        /// Line number.
        line: usize,
        /// What was being read (e.g. "LINES entry").
        what: &'static str,
        /// How many fields it needs.
        expected: usize,
        /// How many it has.
        found: usize,
    },
    /// A `Cairn:` line is malformed (e.g. an unterminated quote or missing fields).
    BadCairn {
        /// Line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MapError::Io { path, source } => {
                write!(f, "cannot read map {}: {source}", path.display())
            }
            MapError::TooLarge { path, bytes } => {
                write!(
                    f,
                    "map {} is too large: {bytes} bytes (limit {MAX_MAP_BYTES})",
                    path.display()
                )
            }
            MapError::BadIntro { line } => {
                write!(
                    f,
                    "line {line}: not an ARIA map (expected \"2D-Map\" as the first line)"
                )
            }
            MapError::BadNumber { line, text } => {
                write!(f, "line {line}: expected a number, found {text:?}")
            }
            MapError::FieldCount {
                line,
                what,
                expected,
                found,
            } => {
                write!(
                    f,
                    "line {line}: {what} needs {expected} numbers, found {found}"
                )
            }
            MapError::BadCairn { line, reason } => {
                write!(f, "line {line}: bad Cairn object: {reason}")
            }
        }
    }
}

impl std::error::Error for MapError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            MapError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// One `Cairn:` map object (goal, home, dock, box, forbidden area, or any custom type).
#[derive(Clone, Debug, PartialEq)]
pub struct MapObject {
    /// The object type, e.g. "Goal", "RobotHome", "Sim.BoxObstacle".
    pub kind: String,
    /// The object's pose (m, rad).
    pub pose: Pose,
    /// The internal name (often empty).
    pub name: String,
    /// The user-visible label, e.g. "room1".
    pub label: String,
    /// Extra numbers after the label converted to metres (e.g. box corners x1 y1 x2 y2).
    pub params: Vec<f64>,
}

impl MapObject {
    /// The rectangle given by the object's two corners, rotated by its heading about its centre,
    /// as four counter-clockwise corners; None if the object has no corner parameters.
    pub fn rectangle(&self) -> Option<[Vec2; 4]> {
        let [x1, y1, x2, y2] = self.params.get(..4)?.try_into().ok()?;
        let c = Vec2::new((x1 + x2) / 2.0, (y1 + y2) / 2.0);
        let (hx, hy) = ((x2 - x1).abs() / 2.0, (y2 - y1).abs() / 2.0);
        let corner = |sx: f64, sy: f64| c + Vec2::new(sx * hx, sy * hy).rotated(self.pose.theta);
        Some([
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ])
    }
}

/// A named place to drive to (a `Goal`, `GoalWithHeading` or `Dock` object).
#[derive(Clone, Debug, PartialEq)]
pub struct Goal {
    /// The label, or the internal name when the label is empty.
    pub name: String,
    /// Where it is (m); the heading matters only for `GoalWithHeading` and `Dock`.
    pub pose: Pose,
    /// Whether the heading is part of the goal.
    pub has_heading: bool,
}

/// A loaded map: walls, laser points and objects, in metres and radians.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Map {
    /// Wall segments from the `LINES` section.
    pub lines: Vec<Segment>,
    /// Obstacle points from the `DATA` section.
    pub points: Vec<Vec2>,
    /// Grid size of the points (m); 0 when the file gives none.
    pub resolution: f64,
    /// All `Cairn:` objects in file order.
    pub objects: Vec<MapObject>,
    /// Object types (beyond `Sim.BoxObstacle`) that `MapInfo: SectorType` lines declare solid
    /// with `Sim.Obstacle=yes`.
    pub solid_kinds: Vec<String>,
}

/// Largest map file accepted (bytes): real maps are well under a megabyte.
pub const MAX_MAP_BYTES: u64 = 256 * 1024 * 1024;

/// Largest magnitude of any number in a map (millimetres or degrees): 1000 km, far beyond any
/// building, so absurd values are reported instead of breaking the geometry.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// The object type that MobileSim treats as a solid box.
pub const BOX_OBSTACLE: &str = "Sim.BoxObstacle";

impl Map {
    /// Where a robot starts: the first `RobotHome`, else the first `Dock`, else the origin
    /// (MobileSim's rule).
    pub fn robot_home(&self) -> Pose {
        let first = |kind: &str| self.objects.iter().find(|o| o.kind == kind).map(|o| o.pose);
        first("RobotHome")
            .or_else(|| first("Dock"))
            .unwrap_or_default()
    }

    /// The goals (`Goal`, `GoalWithHeading`, `Dock`), in file order.
    pub fn goals(&self) -> Vec<Goal> {
        self.objects
            .iter()
            .filter(|o| matches!(o.kind.as_str(), "Goal" | "GoalWithHeading" | "Dock"))
            .map(|o| Goal {
                name: if o.label.is_empty() {
                    o.name.clone()
                } else {
                    o.label.clone()
                },
                pose: o.pose,
                has_heading: o.kind != "Goal",
            })
            .collect()
    }

    /// The goal whose name is `name`, if any.
    pub fn goal(&self, name: &str) -> Option<Goal> {
        self.goals().into_iter().find(|g| g.name == name)
    }

    /// The solid boxes (`Sim.BoxObstacle` and declared solid sector types) as corner quads.
    pub fn boxes(&self) -> Vec<[Vec2; 4]> {
        self.objects
            .iter()
            .filter(|o| o.kind == BOX_OBSTACLE || self.solid_kinds.contains(&o.kind))
            .filter_map(MapObject::rectangle)
            .collect()
    }

    /// The box around the lines, points and boxes (an invalid box for an empty map).
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::empty();
        for s in &self.lines {
            b.union(&s.aabb());
        }
        for p in &self.points {
            b.include(*p);
        }
        for q in self.boxes() {
            b.union(&Aabb::from_points(&q));
        }
        b
    }
}

/// Reads and parses the map file at `path`.
pub fn load_map(path: &Path) -> Result<Map, MapError> {
    let io = |source| MapError::Io {
        path: path.to_owned(),
        source,
    };
    let size = std::fs::metadata(path).map_err(io)?.len();
    if size > MAX_MAP_BYTES {
        return Err(MapError::TooLarge {
            path: path.to_owned(),
            bytes: size,
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    // Old map files may carry Latin-1 labels; a lossy decode keeps them loadable.
    parse_map(&String::from_utf8_lossy(&bytes))
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Header,
    Lines,
    Data,
    /// Another sensor's `<Sensor>_LINES` / `<Sensor>_DATA`, skipped.
    Other,
}

/// Parses the text of an ARIA map.
pub fn parse_map(text: &str) -> Result<Map, MapError> {
    let mut map = Map::default();
    let mut section = Section::Header;
    let mut seen_intro = false;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let s = raw.trim();
        if s.is_empty() {
            continue;
        }
        if !seen_intro {
            if !s.starts_with("2D-Map") {
                return Err(MapError::BadIntro { line });
            }
            seen_intro = true;
            continue;
        }
        match s {
            "LINES" => section = Section::Lines,
            "DATA" => section = Section::Data,
            _ if s.ends_with("_LINES") || s.ends_with("_DATA") => section = Section::Other,
            _ => match section {
                Section::Lines => {
                    let [x1, y1, x2, y2] = numbers::<4>(s, line, "LINES entry")?;
                    map.lines
                        .push(Segment::new(Vec2::new(x1, y1), Vec2::new(x2, y2)));
                }
                Section::Data => {
                    let [x, y] = numbers::<2>(s, line, "DATA point")?;
                    map.points.push(Vec2::new(x, y));
                }
                Section::Other => {}
                Section::Header => header_line(&mut map, s, line)?,
            },
        }
    }
    if !seen_intro {
        return Err(MapError::BadIntro {
            line: text.lines().count().max(1),
        });
    }
    Ok(map)
}

fn header_line(map: &mut Map, s: &str, line: usize) -> Result<(), MapError> {
    let Some((key, rest)) = s.split_once(':') else {
        // Unknown free-form header lines are ignored, as ARIA does.
        return Ok(());
    };
    match key.trim() {
        "Cairn" => map.objects.push(cairn(rest, line)?),
        "Resolution" => map.resolution = number(rest.trim(), line)? / 1000.0,
        "MapInfo" => {
            let tokens = tokenize(rest, line)?;
            let is_sector = tokens.first().is_some_and(|t| t == "SectorType");
            let name = tokens.iter().find_map(|t| t.strip_prefix("Name="));
            let solid = tokens
                .iter()
                .any(|t| t.eq_ignore_ascii_case("Sim.Obstacle=yes"));
            if is_sector
                && solid
                && let Some(name) = name
            {
                map.solid_kinds.push(name.to_string());
            }
        }
        _ => {}
    }
    Ok(())
}

fn number(t: &str, line: usize) -> Result<f64, MapError> {
    t.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && v.abs() <= MAX_MAGNITUDE)
        .ok_or_else(|| MapError::BadNumber {
            line,
            text: t.to_string(),
        })
}

/// Parses exactly `N` whitespace-separated numbers in millimetres and returns them in metres.
fn numbers<const N: usize>(s: &str, line: usize, what: &'static str) -> Result<[f64; N], MapError> {
    let fields: Vec<&str> = s.split_whitespace().collect();
    if fields.len() != N {
        return Err(MapError::FieldCount {
            line,
            what,
            expected: N,
            found: fields.len(),
        });
    }
    let mut out = [0.0; N];
    for (o, f) in out.iter_mut().zip(fields) {
        *o = number(f, line)? / 1000.0;
    }
    Ok(out)
}

/// Splits on whitespace, keeping double-quoted strings whole (quotes removed).
fn tokenize(s: &str, line: usize) -> Result<Vec<String>, MapError> {
    let mut tokens = Vec::new();
    let mut chars = s.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '"' {
            chars.next();
            let mut tok = String::new();
            loop {
                match chars.next() {
                    Some('"') => break,
                    Some(ch) => tok.push(ch),
                    None => {
                        return Err(MapError::BadCairn {
                            line,
                            reason: "unterminated quote".into(),
                        });
                    }
                }
            }
            tokens.push(tok);
        } else {
            let mut tok = String::new();
            while let Some(&ch) = chars.peek() {
                if ch.is_whitespace() {
                    break;
                }
                tok.push(ch);
                chars.next();
            }
            tokens.push(tok);
        }
    }
    Ok(tokens)
}

/// `Cairn: Type x y th "name" ICON "label" [numbers...]`.
fn cairn(rest: &str, line: usize) -> Result<MapObject, MapError> {
    let tokens = tokenize(rest, line)?;
    if tokens.len() < 4 {
        return Err(MapError::BadCairn {
            line,
            reason: format!(
                "needs type, x, y and heading, found {} fields",
                tokens.len()
            ),
        });
    }
    let x = number(&tokens[1], line)? / 1000.0;
    let y = number(&tokens[2], line)? / 1000.0;
    let theta = crate::geometry::normalize_angle(number(&tokens[3], line)?.to_radians());
    let name = tokens.get(4).cloned().unwrap_or_default();
    let label = tokens.get(6).cloned().unwrap_or_default();
    let params = tokens
        .iter()
        .skip(7)
        .map(|t| number(t, line).map(|v| v / 1000.0))
        .collect::<Result<Vec<f64>, MapError>>()?;
    let kind = tokens[0].clone();
    if kind == BOX_OBSTACLE && params.len() < 4 {
        return Err(MapError::BadCairn {
            line,
            reason: format!(
                "{BOX_OBSTACLE} needs 4 corner numbers, found {}",
                params.len()
            ),
        });
    }
    Ok(MapObject {
        kind,
        pose: Pose::new(x, y, theta),
        name,
        label,
        params,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "2D-Map\nResolution: 20\nCairn: RobotHome 5090 3580 90 \"\" ICON \"Home\"\n\
        Cairn: Goal -1000 2000 0 \"\" ICON \"room 1\"  \n\
        Cairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 1000 1000 1500 2000\nLINES\n0 0 1000 0\n\
        DATA\n10 20\n-30 40\n";

    #[test]
    fn parses_sections_and_objects_in_metres() {
        let m = parse_map(SMALL).unwrap();
        assert_eq!(
            m.lines,
            vec![Segment::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0))]
        );
        assert_eq!(m.points.len(), 2);
        assert!((m.points[1].x + 0.03).abs() < 1e-12);
        assert!((m.resolution - 0.02).abs() < 1e-12);
        let home = m.robot_home();
        assert!(
            (home.x - 5.09).abs() < 1e-12
                && (home.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12
        );
        assert_eq!(m.goals().len(), 1);
        assert_eq!(m.goals()[0].name, "room 1");
        let b = m.boxes();
        assert_eq!(b.len(), 1);
        assert!((b[0][2].x - 1.5).abs() < 1e-12 && (b[0][2].y - 2.0).abs() < 1e-12);
    }

    fn err_line(text: &str) -> usize {
        match parse_map(text) {
            Err(MapError::BadIntro { line })
            | Err(MapError::BadNumber { line, .. })
            | Err(MapError::FieldCount { line, .. })
            | Err(MapError::BadCairn { line, .. }) => line,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn malformed_maps_report_the_line() {
        assert_eq!(err_line("hello\n"), 1);
        assert_eq!(err_line(""), 1);
        assert_eq!(err_line("2D-Map\nLINES\n0 0 1 1\n0 0 1\n"), 4);
        assert_eq!(err_line("2D-Map\nLINES\n0 0 1 x\n"), 3);
        assert_eq!(err_line("2D-Map\n\nDATA\n1 2\nnan 3\n"), 5);
        assert_eq!(err_line("2D-Map\nCairn: Goal 1 2\n"), 2);
        assert_eq!(
            err_line("2D-Map\nNumLines: 1\nCairn: Goal 1 2 0 \"oops ICON\n"),
            3
        );
        assert_eq!(
            err_line("2D-Map\nCairn: Sim.BoxObstacle 0 0 0 \"\" ICON \"\" 1 2\n"),
            2
        );
        assert_eq!(err_line("2D-Map\nResolution: fine\n"), 2);
        assert_eq!(err_line("2D-Map\nLINES\n0 0 1e300 0\n"), 3);
        let msg = parse_map("2D-Map\nLINES\n1 2 3\n").unwrap_err().to_string();
        assert!(msg.contains("line 3"), "{msg}");
    }

    #[test]
    fn garbage_never_panics() {
        let mut rng = crate::rng::Rng::new(3);
        let alphabet: Vec<char> = "2D-Map\nLINESDATCairn: \"0123456789.-e \t"
            .chars()
            .collect();
        for _ in 0..2000 {
            let len = (rng.next_u64() % 200) as usize;
            let mut s = String::from("2D-Map\n");
            for _ in 0..len {
                s.push(alphabet[(rng.next_u64() % alphabet.len() as u64) as usize]);
            }
            let _ = parse_map(&s);
        }
    }

    #[test]
    fn missing_file_is_an_io_error() {
        let e = load_map(Path::new("/nonexistent/dir/x.map")).unwrap_err();
        assert!(matches!(e, MapError::Io { .. }));
        assert!(e.to_string().contains("x.map"));
    }
}
