/// A bus operation that failed, naming what it was done to.
#[derive(Debug)]
pub struct BusError {
    what: &'static str,
    subject: String,
    cause: String,
}

impl BusError {
    pub(crate) fn new(what: &'static str, subject: &str, cause: impl std::fmt::Debug) -> Self {
        BusError {
            what,
            subject: subject.to_string(),
            cause: format!("{cause:?}"),
        }
    }
}

impl std::fmt::Display for BusError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} '{}': {}", self.what, self.subject, self.cause)
    }
}

impl std::error::Error for BusError {}
