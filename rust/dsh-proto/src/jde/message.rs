//! Typed otos/oculo messages parsed from and formatted to lines. Units are the protocol's
//! (mm, degrees, µs); `.` is always the decimal point because Rust's formatting ignores locale.
use std::fmt::{self, Write as _};
use std::str::SplitAsciiWhitespace;

/// A sensor stream that clients subscribe to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    Sonar,
    Bumpers,
    Encoders,
    Battery,
    Laser,
    PantiltEncoders,
}

impl Stream {
    const ALL: [Stream; 6] = [
        Stream::Sonar,
        Stream::Bumpers,
        Stream::Encoders,
        Stream::Battery,
        Stream::Laser,
        Stream::PantiltEncoders,
    ];

    /// (subscribe, unsubscribe) codes.
    fn codes(self) -> (u32, u32) {
        match self {
            Stream::Sonar => (2, 3),
            Stream::Bumpers => (8, 9),
            Stream::Encoders => (11, 12),
            Stream::Battery => (14, 15),
            Stream::Laser => (27, 28),
            Stream::PantiltEncoders => (1001, 1002),
        }
    }
}

/// The three image formats of oculo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ImageKind {
    /// 1015/1016: grey, 320×240, 1 byte per pixel.
    Grey,
    /// 1017/1018: colour, 320×240, 3 bytes per pixel in B, G, R order.
    RgbSif,
    /// 1019/1020 (4.x addition): colour of any size.
    Rgb,
}

impl ImageKind {
    const ALL: [ImageKind; 3] = [ImageKind::Grey, ImageKind::RgbSif, ImageKind::Rgb];

    /// (query, reply) codes.
    fn codes(self) -> (u32, u32) {
        match self {
            ImageKind::Grey => (1015, 1016),
            ImageKind::RgbSif => (1017, 1018),
            ImageKind::Rgb => (1019, 1020),
        }
    }
}

/// The header line that precedes an image's raw bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageHeader {
    pub kind: ImageKind,
    pub tag: u64,
    pub device: u32,
    pub columns: u32,
    pub rows: u32,
    pub bytes_per_pixel: u32,
}

impl ImageHeader {
    /// Bytes of image data that follow the header, or `None` if the size overflows.
    pub fn body_len(&self) -> Option<usize> {
        let n = u64::from(self.columns)
            .checked_mul(u64::from(self.rows))?
            .checked_mul(u64::from(self.bytes_per_pixel))?;
        usize::try_from(n).ok()
    }
}

/// A message of either server. Tags are freshness stamps that grow with each reading.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// 0: the client leaves otos.
    Goodbye,
    /// 1000: the client leaves oculo.
    OculoGoodbye,
    Subscribe(Stream),
    Unsubscribe(Stream),
    /// 1: (disc index, range mm) pairs.
    Sonars {
        tag: u64,
        readings: Vec<(u32, f64)>,
    },
    /// 7: (bumper index, touching) pairs.
    Bumpers {
        tag: u64,
        contacts: Vec<(u32, bool)>,
    },
    /// 10: odometry, mm and degrees, time in µs.
    Encoders {
        tag: u64,
        x_mm: f64,
        y_mm: f64,
        theta_deg: f64,
        time_us: u64,
    },
    /// 13: battery voltage.
    Battery {
        tag: u64,
        volts: f64,
    },
    /// 22: translational speed, mm/s; clients send `acc` as 0.0.
    DriveSpeed {
        v_mm_s: f64,
        acc: f64,
    },
    /// 23: rotational speed, deg/s; clients send `acc` as 0.0.
    SteerSpeed {
        w_deg_s: f64,
        acc: f64,
    },
    /// 24: release the motors.
    Limp,
    /// 26: ranges in mm, index 0 the rightmost beam.
    Laser {
        tag: u64,
        ranges_mm: Vec<i32>,
    },
    /// 1003: pan-tilt position, degrees.
    PantiltEncoders {
        tag: u64,
        pan_deg: f64,
        tilt_deg: f64,
    },
    /// 1004.
    PantiltLimitsQuery,
    /// 1005 (4.x layout, no tag): degrees and deg/s.
    PantiltLimits {
        max_pan: f64,
        max_tilt: f64,
        min_pan: f64,
        min_tilt: f64,
        max_pan_speed: f64,
        max_tilt_speed: f64,
    },
    /// 1006: absolute target in degrees, with speeds (deg/s) in the four-argument form.
    PantiltPosition {
        pan_deg: f64,
        tilt_deg: f64,
        speeds: Option<(f64, f64)>,
    },
    /// 1015 / 1017 / 1019: ask for one frame of a device.
    ImageQuery {
        kind: ImageKind,
        device: u32,
    },
    /// 1016 / 1018 / 1020: the header of a frame; its raw bytes follow.
    ImageHeader(ImageHeader),
}

/// Why a line is not a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JdeError {
    /// The line is not ASCII/UTF-8 text.
    NotText,
    /// The code is a number but no message has it.
    UnknownCode(u32),
    /// A field is not a (finite) number of the right kind.
    BadNumber { field: &'static str, text: String },
    /// The line ended before a field.
    Missing { field: &'static str },
}

impl fmt::Display for JdeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotText => write!(f, "line is not text"),
            Self::UnknownCode(c) => write!(f, "unknown message code {c}"),
            Self::BadNumber { field, text } => write!(f, "field {field} is not a number: {text:?}"),
            Self::Missing { field } => write!(f, "line ends before field {field}"),
        }
    }
}

impl std::error::Error for JdeError {}

/// The fields of a line after its code.
struct Fields<'a>(SplitAsciiWhitespace<'a>);

impl<'a> Fields<'a> {
    fn token(&mut self, field: &'static str) -> Result<&'a str, JdeError> {
        self.0.next().ok_or(JdeError::Missing { field })
    }

    fn num<T: std::str::FromStr>(&mut self, field: &'static str) -> Result<T, JdeError> {
        let text = self.token(field)?;
        text.parse().map_err(|_| JdeError::BadNumber {
            field,
            text: text.to_owned(),
        })
    }

    fn float(&mut self, field: &'static str) -> Result<f64, JdeError> {
        let text = self.token(field)?;
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(JdeError::BadNumber {
                field,
                text: text.to_owned(),
            }),
        }
    }

    /// Optional trailing float: absent is `None`, present but bad is an error.
    fn opt_float(&mut self, field: &'static str) -> Result<Option<f64>, JdeError> {
        match self.0.clone().next() {
            None => Ok(None),
            Some(_) => self.float(field).map(Some),
        }
    }

    /// All remaining fields, each parsed by `item` (which may consume several tokens).
    fn rest<T>(
        &mut self,
        mut item: impl FnMut(&mut Self) -> Result<T, JdeError>,
    ) -> Result<Vec<T>, JdeError> {
        let mut out = Vec::new();
        while self.0.clone().next().is_some() {
            out.push(item(self)?);
        }
        Ok(out)
    }
}

/// Non-finite values have no representation in the protocol; they are written as 0.
fn finite(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

impl Message {
    /// Parses one line (without or with its newline). Blank lines and `#` comments give
    /// `Ok(None)`; arguments beyond those a message defines are ignored.
    pub fn parse(line: &[u8]) -> Result<Option<Message>, JdeError> {
        let line = std::str::from_utf8(line).map_err(|_| JdeError::NotText)?;
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            return Ok(None);
        }
        let mut f = Fields(trimmed.split_ascii_whitespace());
        let code: u32 = f.num("code")?;
        if let Some(s) = Stream::ALL.iter().find(|s| s.codes().0 == code) {
            return Ok(Some(Message::Subscribe(*s)));
        }
        if let Some(s) = Stream::ALL.iter().find(|s| s.codes().1 == code) {
            return Ok(Some(Message::Unsubscribe(*s)));
        }
        if let Some(kind) = ImageKind::ALL.iter().copied().find(|k| k.codes().0 == code) {
            return Ok(Some(Message::ImageQuery {
                kind,
                device: f.num("device")?,
            }));
        }
        if let Some(kind) = ImageKind::ALL.iter().copied().find(|k| k.codes().1 == code) {
            return Ok(Some(Message::ImageHeader(ImageHeader {
                kind,
                tag: f.num("tag")?,
                device: f.num("device")?,
                columns: f.num("columns")?,
                rows: f.num("rows")?,
                bytes_per_pixel: f.num("bytesperpixel")?,
            })));
        }
        let message = match code {
            0 => Message::Goodbye,
            1000 => Message::OculoGoodbye,
            1 => Message::Sonars {
                tag: f.num("tag")?,
                readings: f.rest(|f| Ok((f.num("sensor")?, f.float("reading")?)))?,
            },
            7 => Message::Bumpers {
                tag: f.num("tag")?,
                contacts: f.rest(|f| Ok((f.num("sensor")?, f.num::<u8>("contact")? != 0)))?,
            },
            10 => Message::Encoders {
                tag: f.num("tag")?,
                x_mm: f.float("x")?,
                y_mm: f.float("y")?,
                theta_deg: f.float("theta")?,
                time_us: f.num("time")?,
            },
            13 => Message::Battery {
                tag: f.num("tag")?,
                volts: f.float("volts")?,
            },
            22 => Message::DriveSpeed {
                v_mm_s: f.float("v")?,
                acc: f.opt_float("acc")?.unwrap_or(0.0),
            },
            23 => Message::SteerSpeed {
                w_deg_s: f.float("w")?,
                acc: f.opt_float("acc")?.unwrap_or(0.0),
            },
            24 => Message::Limp,
            26 => Message::Laser {
                tag: f.num("tag")?,
                ranges_mm: f.rest(|f| f.num("range"))?,
            },
            1003 => Message::PantiltEncoders {
                tag: f.num("tag")?,
                pan_deg: f.float("pan")?,
                tilt_deg: f.float("tilt")?,
            },
            1004 => Message::PantiltLimitsQuery,
            1005 => Message::PantiltLimits {
                max_pan: f.float("max_pan")?,
                max_tilt: f.float("max_tilt")?,
                min_pan: f.float("min_pan")?,
                min_tilt: f.float("min_tilt")?,
                max_pan_speed: f.float("max_pan_speed")?,
                max_tilt_speed: f.float("max_tilt_speed")?,
            },
            1006 => {
                let pan_deg = f.float("pan")?;
                let tilt_deg = f.float("tilt")?;
                let speeds = match f.opt_float("pan_speed")? {
                    Some(pan_speed) => Some((pan_speed, f.float("tilt_speed")?)),
                    None => None,
                };
                Message::PantiltPosition {
                    pan_deg,
                    tilt_deg,
                    speeds,
                }
            }
            other => return Err(JdeError::UnknownCode(other)),
        };
        Ok(Some(message))
    }

    /// The line for this message, newline included, in the formats JDE clients print.
    pub fn to_line(&self) -> String {
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_line(&mut s);
        s.push('\n');
        s
    }

    fn write_line(&self, s: &mut String) -> fmt::Result {
        match self {
            Message::Goodbye => write!(s, "0"),
            Message::OculoGoodbye => write!(s, "1000"),
            Message::Subscribe(st) => write!(s, "{}", st.codes().0),
            Message::Unsubscribe(st) => write!(s, "{}", st.codes().1),
            Message::Sonars { tag, readings } => {
                write!(s, "1 {tag}")?;
                readings
                    .iter()
                    .try_for_each(|(i, mm)| write!(s, " {i} {:.1}", finite(*mm)))
            }
            Message::Bumpers { tag, contacts } => {
                write!(s, "7 {tag}")?;
                contacts
                    .iter()
                    .try_for_each(|(i, on)| write!(s, " {i} {}", u8::from(*on)))
            }
            Message::Encoders {
                tag,
                x_mm,
                y_mm,
                theta_deg,
                time_us,
            } => write!(
                s,
                "10 {tag} {:.1} {:.1} {:.5} {time_us}",
                finite(*x_mm),
                finite(*y_mm),
                finite(*theta_deg)
            ),
            Message::Battery { tag, volts } => write!(s, "13 {tag} {:.1}", finite(*volts)),
            Message::DriveSpeed { v_mm_s, acc } => {
                write!(s, "22 {:.1} {:.1}", finite(*v_mm_s), finite(*acc))
            }
            Message::SteerSpeed { w_deg_s, acc } => {
                write!(s, "23 {:.1} {:.1}", finite(*w_deg_s), finite(*acc))
            }
            Message::Limp => write!(s, "24"),
            Message::Laser { tag, ranges_mm } => {
                write!(s, "26 {tag}")?;
                ranges_mm.iter().try_for_each(|r| write!(s, " {r}"))
            }
            Message::PantiltEncoders {
                tag,
                pan_deg,
                tilt_deg,
            } => {
                write!(
                    s,
                    "1003 {tag} {:.6} {:.6}",
                    finite(*pan_deg),
                    finite(*tilt_deg)
                )
            }
            Message::PantiltLimitsQuery => write!(s, "1004"),
            Message::PantiltLimits {
                max_pan,
                max_tilt,
                min_pan,
                min_tilt,
                max_pan_speed,
                max_tilt_speed,
            } => {
                write!(s, "1005")?;
                [
                    max_pan,
                    max_tilt,
                    min_pan,
                    min_tilt,
                    max_pan_speed,
                    max_tilt_speed,
                ]
                .iter()
                .try_for_each(|v| write!(s, " {:.6}", finite(**v)))
            }
            Message::PantiltPosition {
                pan_deg,
                tilt_deg,
                speeds,
            } => {
                write!(s, "1006 {:.1} {:.1}", finite(*pan_deg), finite(*tilt_deg))?;
                match speeds {
                    Some((p, t)) => write!(s, " {:.1} {:.1}", finite(*p), finite(*t)),
                    None => Ok(()),
                }
            }
            Message::ImageQuery { kind, device } => write!(s, "{} {device}", kind.codes().0),
            Message::ImageHeader(h) => write!(
                s,
                "{} {} {} {} {} {}",
                h.kind.codes().1,
                h.tag,
                h.device,
                h.columns,
                h.rows,
                h.bytes_per_pixel
            ),
        }
    }
}
