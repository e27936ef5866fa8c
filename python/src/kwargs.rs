//! Python keyword arguments as a serde map, so they deserialize into the
//! library's own option structs: an unknown keyword is the library's
//! error naming it, and a non-finite float reaches the library's checks.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use serde::de::value::{Error, MapDeserializer};
use serde::de::{self, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

/// One keyword argument's value.
enum Arg {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
}

impl Arg {
    fn of(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Arg> {
        Ok(if v.is_instance_of::<PyBool>() {
            Arg::Bool(v.extract()?)
        } else if v.is_instance_of::<PyInt>() {
            Arg::Int(v.extract()?)
        } else if v.is_instance_of::<PyFloat>() {
            Arg::Float(v.extract()?)
        } else if v.is_instance_of::<PyString>() {
            Arg::Str(v.extract()?)
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{key} must be a bool, int, float or str, got {}",
                v.get_type().name()?
            )));
        })
    }
}

/// Deserializes `T` from `kwargs`; one given as None keeps its default.
pub fn from_kwargs<T: de::DeserializeOwned>(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<T> {
    let mut args = Vec::new();
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        if !v.is_none() {
            let arg = Arg::of(&key, &v)?;
            args.push((key, arg));
        }
    }
    T::deserialize(MapDeserializer::<_, Error>::new(args.into_iter()))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

impl<'de> IntoDeserializer<'de, Error> for Arg {
    type Deserializer = Arg;
    fn into_deserializer(self) -> Arg {
        self
    }
}

impl<'de> de::Deserializer<'de> for Arg {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self {
            Arg::Bool(b) => v.visit_bool(b),
            Arg::Int(i) => v.visit_i64(i),
            Arg::Float(f) => v.visit_f64(f),
            Arg::Str(s) => v.visit_string(s),
        }
    }

    // A keyword given (`None` ones are left out above) is an option's value.
    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        v.visit_some(self)
    }

    // A string names a unit variant (`tool="suction"`).
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, Error> {
        match self {
            Arg::Str(s) => v.visit_enum(s.into_deserializer()),
            other => other.deserialize_any(v),
        }
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct newtype_struct seq tuple
        tuple_struct map struct identifier ignored_any
    }
}
