//! The string options of the Python API as enums, converted once at the boundary: each
//! option's `FromPyObject` accepts exactly its strings and otherwise raises the one
//! ValueError ("`name` must be one of 'a', 'b', got …"), as `lambdacirc._choices.choice`
//! words it for the options checked in Python.

use super::args::short_str;
use crate::operator::Op;
use crate::paradiag::collocation::Family;
use crate::solve::Singular;
use crate::toeplitz::Method;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Declares an option enum, its accepted strings and its conversion from Python.
macro_rules! option_enum {
    ($(#[$doc:meta])* $name:ident, $what:literal, { $($(#[$vdoc:meta])* $s:literal => $v:ident),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub(crate) enum $name {
            $($(#[$vdoc])* $v),+
        }

        impl $name {
            /// The accepted strings, in the order the error lists them.
            pub(crate) const NAMES: &'static [&'static str] = &[$($s),+];

            /// The option's string.
            #[allow(dead_code)]
            pub(crate) fn as_str(self) -> &'static str {
                match self {
                    $(Self::$v => $s),+
                }
            }
        }

        impl<'a, 'py> FromPyObject<'a, 'py> for $name {
            type Error = PyErr;
            fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                if let Ok(s) = obj.extract::<String>() {
                    match s.as_str() {
                        $($s => return Ok(Self::$v),)+
                        _ => {}
                    }
                }
                Err(not_one_of($what, Self::NAMES, &obj.to_owned()))
            }
        }
    };
}

/// The ValueError of an option `what` given `got`, listing the accepted `names`.
pub(crate) fn not_one_of(what: &str, names: &[&str], got: &Bound<'_, PyAny>) -> PyErr {
    let accepted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    // A string as Python shows it ('cg'), as `lambdacirc._choices.choice` does.
    let shown = match got.is_instance_of::<pyo3::types::PyString>() {
        true => got
            .repr()
            .map_or_else(|_| short_str(got), |r| short_str(r.as_any())),
        false => short_str(got),
    };
    PyValueError::new_err(format!(
        "{what} must be one of {}, got {shown}",
        accepted.join(", ")
    ))
}

option_enum!(
    /// `trans` of the products: the operator, its transpose or its adjoint.
    Trans, "trans", {
        /// The operator.
        "N" => N,
        /// Its transpose.
        "T" => T,
        /// Its conjugate transpose.
        "H" => H,
    }
);

impl From<Trans> for Op {
    fn from(t: Trans) -> Op {
        match t {
            Trans::N => Op::Plain,
            Trans::T => Op::Transpose,
            Trans::H => Op::Adjoint,
        }
    }
}

option_enum!(
    /// `singular` of `LambdaCirculant.solve`.
    SingularArg, "singular", {
        /// numpy.linalg.LinAlgError for a singular Φ.
        "raise" => Raise,
        /// The modal pseudo-inverse solution.
        "lstsq" => Lstsq,
    }
);

impl From<SingularArg> for Singular {
    fn from(s: SingularArg) -> Singular {
        match s {
            SingularArg::Raise => Singular::Error,
            SingularArg::Lstsq => Singular::LeastSquares,
        }
    }
}

option_enum!(
    /// `method` of `Toeplitz.solve`.
    MethodArg, "method", {
        /// Chosen from T's structure.
        "auto" => Auto,
        /// Preconditioned conjugate gradients.
        "cg" => Cg,
        /// Restarted GMRES.
        "gmres" => Gmres,
        /// Substitution.
        "triangular" => Triangular,
        /// Levinson's recursion.
        "levinson" => Levinson,
    }
);

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Auto => Method::Auto,
            MethodArg::Cg => Method::Cg,
            MethodArg::Gmres => Method::Gmres,
            MethodArg::Triangular => Method::Triangular,
            MethodArg::Levinson => Method::Levinson,
        }
    }
}

/// The string of a method that ran.
pub(crate) fn method_name(m: Method) -> &'static str {
    match m {
        Method::Auto => MethodArg::Auto.as_str(),
        Method::Cg => MethodArg::Cg.as_str(),
        Method::Gmres => MethodArg::Gmres.as_str(),
        Method::Triangular => MethodArg::Triangular.as_str(),
        Method::Levinson => MethodArg::Levinson.as_str(),
    }
}

option_enum!(
    /// `method` of `MultilevelToeplitz.solve`.
    MultilevelMethodArg, "method", {
        /// CG for a Hermitian T, GMRES otherwise.
        "auto" => Auto,
        /// Preconditioned conjugate gradients.
        "cg" => Cg,
        /// Restarted GMRES.
        "gmres" => Gmres,
    }
);

impl From<MultilevelMethodArg> for crate::multilevel::MultilevelMethod {
    fn from(m: MultilevelMethodArg) -> Self {
        match m {
            MultilevelMethodArg::Auto => Self::Auto,
            MultilevelMethodArg::Cg => Self::Cg,
            MultilevelMethodArg::Gmres => Self::Gmres,
        }
    }
}

option_enum!(
    /// The string form of `Toeplitz.solve`'s `preconditioner`.
    PrecName, "preconditioner", {
        /// Strang's λ = 1 preconditioner.
        "strang" => Strang,
        /// T. Chan's optimal λ = 1 preconditioner.
        "optimal" => Optimal,
    }
);

option_enum!(
    /// `scheme` of `lambdacirc.paradiag.tableau`: a collocation-type Runge–Kutta family.
    SchemeArg, "scheme", {
        /// Gauss–Legendre collocation.
        "gauss" => Gauss,
        /// Radau IIA collocation.
        "radau-iia" => RadauIIA,
        /// Lobatto IIIC.
        "lobatto-iiic" => LobattoIIIC,
    }
);

impl From<SchemeArg> for Family {
    fn from(s: SchemeArg) -> Family {
        match s {
            SchemeArg::Gauss => Family::Gauss,
            SchemeArg::RadauIIA => Family::RadauIIA,
            SchemeArg::LobattoIIIC => Family::LobattoIIIC,
        }
    }
}
