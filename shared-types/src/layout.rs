//! Machine-readable descriptions of the fixed-layout messages.
//!
//! Every message type can describe itself as a [`TypeLayout`]: its iceoryx2 type name, size,
//! alignment and the offset and type of every field. The recorder stores this description as
//! the MCAP schema of each channel, so that a reader without this crate can decode the bytes,
//! and foreign-language peers (Python `ctypes`, C++) can check their mirror of a type.

use serde::{Deserialize, Serialize};

/// A primitive field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scalar {
    U8,
    U16,
    U32,
    U64,
    I32,
    I64,
    F32,
    F64,
}

impl Scalar {
    /// Size of one value in bytes.
    pub const fn size(self) -> usize {
        match self {
            Scalar::U8 => 1,
            Scalar::U16 => 2,
            Scalar::U32 | Scalar::I32 | Scalar::F32 => 4,
            Scalar::U64 | Scalar::I64 | Scalar::F64 => 8,
        }
    }
}

/// The type of one field: a scalar, a fixed-length array or a nested struct.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum FieldType {
    Scalar { scalar: Scalar },
    Array { element: Box<FieldType>, len: usize },
    Struct { layout: TypeLayout },
}

impl FieldType {
    /// Size of the field in bytes.
    pub fn size(&self) -> usize {
        match self {
            FieldType::Scalar { scalar } => scalar.size(),
            FieldType::Array { element, len } => element.size() * len,
            FieldType::Struct { layout } => layout.size,
        }
    }
}

/// One named field at a byte offset from the start of its struct.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldLayout {
    /// Field name; names starting with `_` are explicit padding.
    pub name: String,
    pub offset: usize,
    #[serde(rename = "type")]
    pub ty: FieldType,
}

/// The complete byte layout of a `#[repr(C)]` message type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TypeLayout {
    /// The iceoryx2 type name (`#[type_name]`), e.g. `react::RovState`.
    pub type_name: String,
    pub size: usize,
    pub align: usize,
    pub fields: Vec<FieldLayout>,
    /// Messages with a variable-length tail (the SDF map): after the `size` bytes of fields,
    /// the rest of the message is an array of this scalar.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trailing: Option<Scalar>,
}

/// A fixed-layout message type's [`TypeLayout`] through a trait, for code generic over
/// message types. Implemented by [`fixed_layout!`].
pub trait HasLayout {
    fn type_layout() -> TypeLayout;
}

/// Types that can describe their own byte layout.
pub trait Describe {
    fn field_type() -> FieldType;
}

macro_rules! describe_scalar {
    ($($t:ty => $s:ident),* $(,)?) => {
        $(impl Describe for $t {
            fn field_type() -> FieldType {
                FieldType::Scalar { scalar: Scalar::$s }
            }
        })*
    };
}

describe_scalar!(u8 => U8, u16 => U16, u32 => U32, u64 => U64, i32 => I32, i64 => I64, f32 => F32, f64 => F64);

impl<T: Describe, const N: usize> Describe for [T; N] {
    fn field_type() -> FieldType {
        FieldType::Array {
            element: Box::new(T::field_type()),
            len: N,
        }
    }
}

/// Why a byte buffer could not be decoded with a layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DecodeError {
    WrongSize {
        type_name: String,
        expected: usize,
        actual: usize,
    },
    FieldOutOfBounds {
        field: String,
    },
}

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecodeError::WrongSize {
                type_name,
                expected,
                actual,
            } => write!(f, "{type_name}: expected {expected} bytes, got {actual}"),
            DecodeError::FieldOutOfBounds { field } => {
                write!(f, "field '{field}' lies outside the message")
            }
        }
    }
}

impl std::error::Error for DecodeError {}

/// Decodes `bytes` with `layout` alone, into JSON (padding fields are left out).
///
/// This is what an outside reader of a recording does with the schema record; the tests use it
/// to prove the schema is complete.
pub fn decode(layout: &TypeLayout, bytes: &[u8]) -> Result<serde_json::Value, DecodeError> {
    let fits = match layout.trailing {
        None => bytes.len() == layout.size,
        Some(element) => {
            bytes.len() >= layout.size && (bytes.len() - layout.size).is_multiple_of(element.size())
        }
    };
    if !fits {
        return Err(DecodeError::WrongSize {
            type_name: layout.type_name.clone(),
            expected: layout.size,
            actual: bytes.len(),
        });
    }
    let mut value = decode_struct(layout, &bytes[..layout.size])?;
    if let (Some(element), serde_json::Value::Object(object)) = (layout.trailing, &mut value) {
        let tail = bytes[layout.size..]
            .chunks_exact(element.size())
            .map(|b| decode_scalar(element, b))
            .collect();
        object.insert("trailing".to_string(), serde_json::Value::Array(tail));
    }
    Ok(value)
}

fn decode_struct(layout: &TypeLayout, bytes: &[u8]) -> Result<serde_json::Value, DecodeError> {
    let mut object = serde_json::Map::new();
    for field in layout.fields.iter().filter(|f| !f.name.starts_with('_')) {
        let end = field.offset + field.ty.size();
        let slice = bytes
            .get(field.offset..end)
            .ok_or_else(|| DecodeError::FieldOutOfBounds {
                field: field.name.clone(),
            })?;
        object.insert(field.name.clone(), decode_field(&field.ty, slice)?);
    }
    Ok(serde_json::Value::Object(object))
}

fn decode_field(ty: &FieldType, bytes: &[u8]) -> Result<serde_json::Value, DecodeError> {
    Ok(match ty {
        FieldType::Scalar { scalar } => decode_scalar(*scalar, bytes),
        FieldType::Array { element, len } => {
            let step = element.size();
            let items = (0..*len)
                .map(|i| decode_field(element, &bytes[i * step..(i + 1) * step]))
                .collect::<Result<Vec<_>, _>>()?;
            serde_json::Value::Array(items)
        }
        FieldType::Struct { layout } => decode_struct(layout, bytes)?,
    })
}

fn decode_scalar(scalar: Scalar, b: &[u8]) -> serde_json::Value {
    // Messages are written in the host's (little-endian) byte order; the layout is only used on
    // little-endian machines, which is what iceoryx2's shared memory implies anyway.
    fn arr<const N: usize>(b: &[u8]) -> [u8; N] {
        b[..N].try_into().expect("slice length checked by caller")
    }
    match scalar {
        Scalar::U8 => b[0].into(),
        Scalar::U16 => u16::from_le_bytes(arr(b)).into(),
        Scalar::U32 => u32::from_le_bytes(arr(b)).into(),
        Scalar::U64 => u64::from_le_bytes(arr(b)).into(),
        Scalar::I32 => i32::from_le_bytes(arr(b)).into(),
        Scalar::I64 => i64::from_le_bytes(arr(b)).into(),
        Scalar::F32 => json_float(f32::from_le_bytes(arr(b)) as f64),
        Scalar::F64 => json_float(f64::from_le_bytes(arr(b))),
    }
}

/// JSON has no NaN or infinity; they are written as strings so that nothing is lost silently.
fn json_float(value: f64) -> serde_json::Value {
    serde_json::Number::from_f64(value)
        .map(serde_json::Value::Number)
        .unwrap_or_else(|| serde_json::Value::String(value.to_string()))
}

/// Declares a fixed-layout message: `#[repr(C)]`, `ZeroCopySend` with an explicit type name,
/// compile-time checks that its size and alignment are as stated and that it has no implicit
/// padding, and a [`TypeLayout`] description generated from the field list.
#[macro_export]
macro_rules! fixed_layout {
    (
        #[layout(type_name = $type_name:literal, size = $size:literal, align = $align:literal)]
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
        #[type_name($type_name)]
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty ),*
        }

        const _: () = {
            assert!(::core::mem::size_of::<$name>() == $size, concat!("size of ", stringify!($name)));
            assert!(::core::mem::align_of::<$name>() == $align, concat!("alignment of ", stringify!($name)));
            // The sum of the field sizes equals the struct size: all padding is explicit.
            assert!(0 $(+ ::core::mem::size_of::<$ty>())* == $size, concat!("implicit padding in ", stringify!($name)));
        };

        impl $name {
            /// The iceoryx2 type name, shared with foreign-language peers.
            pub const TYPE_NAME: &'static str = $type_name;

            /// The byte layout of this type.
            pub fn layout() -> $crate::layout::TypeLayout {
                $crate::layout::TypeLayout {
                    type_name: $type_name.to_string(),
                    size: $size,
                    align: $align,
                    fields: vec![$($crate::layout::FieldLayout {
                        name: stringify!($field).to_string(),
                        offset: ::core::mem::offset_of!($name, $field),
                        ty: <$ty as $crate::layout::Describe>::field_type(),
                    }),*],
                    trailing: None,
                }
            }

            /// An all-zero value.
            pub fn zeroed() -> Self {
                // SAFETY: every field is an integer, a float, or an array or struct of those
                // (enforced by `Describe`), for which the all-zero bit pattern is valid.
                unsafe { ::core::mem::zeroed() }
            }
        }

        impl $crate::layout::HasLayout for $name {
            fn type_layout() -> $crate::layout::TypeLayout {
                Self::layout()
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::zeroed()
            }
        }

        impl $crate::layout::Describe for $name {
            fn field_type() -> $crate::layout::FieldType {
                $crate::layout::FieldType::Struct { layout: Self::layout() }
            }
        }

        // SAFETY: `#[repr(C)]`, no implicit padding (asserted above), and every field is plain
        // data for which any bit pattern is a valid value.
        unsafe impl $crate::layout::PlainBytes for $name {}
    };
}

/// Plain-data message types whose every byte is initialised and every bit pattern valid, so
/// they can be viewed as bytes and rebuilt from bytes. Implemented by [`fixed_layout!`] only.
///
/// # Safety
/// Implementors must be `#[repr(C)]`, contain no implicit padding, and consist only of
/// integers and floats.
pub unsafe trait PlainBytes: Copy + Sized + 'static {
    /// The value's bytes, exactly as they travel in shared memory and into a recording.
    fn as_bytes(&self) -> &[u8] {
        // SAFETY: guaranteed by the trait's contract: no padding, all bytes initialised.
        unsafe { std::slice::from_raw_parts(self as *const Self as *const u8, size_of::<Self>()) }
    }

    /// Rebuilds a value from exactly `size_of::<Self>()` bytes.
    fn from_bytes(bytes: &[u8]) -> Option<Self> {
        if bytes.len() != size_of::<Self>() {
            return None;
        }
        // SAFETY: length checked; any bit pattern is valid by the trait's contract;
        // `read_unaligned` copes with any alignment of the source.
        Some(unsafe { std::ptr::read_unaligned(bytes.as_ptr() as *const Self) })
    }
}
