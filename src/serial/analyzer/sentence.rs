//! The analyzer line's sentence codec: NMEA-style `$FIELD,FIELD,…*HH\r\n`
//! with the XOR checksum, at most [`MAX_SENTENCE`] characters.

/// Longest sentence, `$`, `*HH` and `\r\n` included (the NMEA 0183 limit).
pub const MAX_SENTENCE: usize = 82;

/// Why a sentence could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SentenceError {
    /// Longer than [`MAX_SENTENCE`].
    #[error("sentence of {len} bytes exceeds {max}")]
    TooLong {
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// No leading `$`, or no `*HH`.
    #[error("not a sentence: '{0}'")]
    Framing(String),
    /// A byte outside printable ASCII, or a `$`/`*` inside.
    #[error("byte 0x{0:02X} not allowed in a sentence")]
    BadByte(u8),
    /// The checksum does not match.
    #[error("checksum mismatch: sentence says {received:02X}, body gives {computed:02X}")]
    Checksum {
        /// In the sentence.
        received: u8,
        /// Of the body.
        computed: u8,
    },
    /// A field is missing or does not parse.
    #[error("bad or missing field {0}")]
    Field(&'static str),
    /// An unknown sentence.
    #[error("unknown sentence '{0}'")]
    Unknown(String),
}

/// XOR of the bytes (NMEA 0183 checksum).
#[must_use]
pub fn xor_checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |a, b| a ^ b)
}

/// `$f1,f2,…*HH\r\n`.
///
/// # Errors
/// A field with a forbidden byte (`$`, `*`, `,`, non-printable) or too long.
pub fn encode_sentence(fields: &[&str]) -> Result<Vec<u8>, SentenceError> {
    for f in fields {
        if let Some(&b) = f
            .as_bytes()
            .iter()
            .find(|&&b| !(0x20..=0x7E).contains(&b) || b == b'$' || b == b'*' || b == b',')
        {
            return Err(SentenceError::BadByte(b));
        }
    }
    let body = fields.join(",");
    let len = body.len() + 6;
    if len > MAX_SENTENCE {
        return Err(SentenceError::TooLong {
            len,
            max: MAX_SENTENCE,
        });
    }
    Ok(format!("${body}*{:02X}\r\n", xor_checksum(body.as_bytes())).into_bytes())
}

/// The fields of a received sentence (without its line feed).
///
/// # Errors
/// Framing, bytes, checksum, length.
pub fn decode_sentence(raw: &[u8]) -> Result<Vec<String>, SentenceError> {
    let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
    if raw.len() + 2 > MAX_SENTENCE {
        return Err(SentenceError::TooLong {
            len: raw.len() + 2,
            max: MAX_SENTENCE,
        });
    }
    let text = String::from_utf8_lossy(raw).into_owned();
    let framing = || SentenceError::Framing(text.clone());
    let rest = raw.strip_prefix(b"$").ok_or_else(framing)?;
    let star = rest.iter().rposition(|&b| b == b'*').ok_or_else(framing)?;
    let (body, hh) = (&rest[..star], &rest[star + 1..]);
    if let Some(&b) = body
        .iter()
        .find(|&&b| !(0x20..=0x7E).contains(&b) || b == b'$' || b == b'*')
    {
        return Err(SentenceError::BadByte(b));
    }
    let received = std::str::from_utf8(hh)
        .ok()
        .filter(|h| {
            h.len() == 2
                && h.bytes()
                    .all(|b| b.is_ascii_digit() || (b'A'..=b'F').contains(&b))
        })
        .and_then(|h| u8::from_str_radix(h, 16).ok())
        .ok_or_else(framing)?;
    let computed = xor_checksum(body);
    if received != computed {
        return Err(SentenceError::Checksum { received, computed });
    }
    Ok(String::from_utf8_lossy(body)
        .split(',')
        .map(str::to_owned)
        .collect())
}
