//! The client-name field a JDE client writes right after connecting: 20 bytes, NUL-padded.

/// Length of the name field.
pub const NAME_LEN: usize = 20;

/// The name field for `name`, cut at 20 bytes (no NUL is needed when it fills the field).
pub fn encode_name(name: &str) -> [u8; NAME_LEN] {
    let mut field = [0u8; NAME_LEN];
    let bytes = name.as_bytes();
    let n = bytes.len().min(NAME_LEN);
    field[..n].copy_from_slice(&bytes[..n]);
    field
}

/// The name in a received field: the bytes before the first NUL, invalid UTF-8 replaced.
pub fn parse_name(field: &[u8; NAME_LEN]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(NAME_LEN);
    String::from_utf8_lossy(&field[..end]).into_owned()
}
