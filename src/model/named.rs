//! One pattern for the enums an operator names: the methods of the TCP and
//! focus calibrations and of teaching (`--method paper|best`, the GUI's
//! choice, the reports and files). [`named_enum!`] declares the enum with
//! its names once; it gets `ALL`, `name`, `Display` and a `FromStr` whose
//! error lists what is accepted.

/// "a or b", "a, b or c": the accepted names in an error.
#[must_use]
pub fn one_of(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => (*one).to_owned(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Declare an enum whose variants an operator names:
///
/// ```text
/// named_enum! {
///     /// Which method.
///     #[derive(Clone, Copy, Debug, PartialEq, Eq)]
///     pub enum Method("method") {
///         /// The paper's.
///         Paper = "paper",
///         /// Ours.
///         Best = "best",
///     }
/// }
/// ```
///
/// The string in parentheses says what the names are of, for the error of
/// an unknown one ("unknown method \"x\" (expected paper or best)").
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident($what:literal) {
            $($(#[$vmeta:meta])* $variant:ident = $text:literal),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $name {
            $($(#[$vmeta])* $variant),+
        }

        impl $name {
            /// Every variant, in order.
            pub const ALL: &'static [Self] = &[$(Self::$variant),+];

            /// The name an operator types and reads.
            #[must_use]
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $text),+
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($text => Ok(Self::$variant),)+
                    other => Err(format!(
                        "unknown {} \"{other}\" (expected {})",
                        $what,
                        $crate::model::named::one_of(&[$($text),+])
                    )),
                }
            }
        }
    };
}
pub(crate) use named_enum;

#[cfg(test)]
mod tests {
    use super::*;

    named_enum! {
        /// A test enum.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        enum Pick("pick") {
            /// One.
            A = "alpha",
            /// Two.
            B = "beta",
            /// Three.
            C = "gamma",
        }
    }

    #[test]
    fn names_parse_back_and_an_unknown_one_lists_the_choices() {
        for p in Pick::ALL {
            assert_eq!(p.name().parse::<Pick>(), Ok(*p));
            assert_eq!(p.to_string(), p.name());
        }
        assert_eq!(
            "delta".parse::<Pick>(),
            Err("unknown pick \"delta\" (expected alpha, beta or gamma)".to_owned())
        );
        assert_eq!(one_of(&["paper", "best"]), "paper or best");
    }
}
