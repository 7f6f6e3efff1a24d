//! The case fields a parameter sweep may vary (`--param`), their values (`--values`) and the
//! case variant each value makes: the case file with that one field set, validated again.

use ecap_scene::{Case, CaseError, CaseFile};

/// A case field the parameter sweep can vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Param {
    /// `contact.die_friction`: Coulomb coefficient at the die walls.
    DieFriction,
    /// `contact.piston_friction`: Coulomb coefficient at the piston face.
    PistonFriction,
}

/// Every accepted parameter, in the order `--param`'s error lists them.
pub const PARAMS: &[Param] = &[Param::DieFriction, Param::PistonFriction];

impl Param {
    /// The dotted case-file field, as given to `--param`.
    pub fn field(self) -> &'static str {
        match self {
            Param::DieFriction => "contact.die_friction",
            Param::PistonFriction => "contact.piston_friction",
        }
    }

    /// Axis label of the charts.
    pub fn label(self) -> &'static str {
        match self {
            Param::DieFriction => "die friction coefficient mu",
            Param::PistonFriction => "piston friction coefficient mu",
        }
    }

    /// The field by its dotted name; any other name is an error listing the accepted ones.
    pub fn parse(name: &str) -> Result<Param, CaseError> {
        PARAMS.iter().copied().find(|p| p.field() == name.trim()).ok_or_else(|| CaseError::Invalid {
            path: "--param".into(),
            field: name.to_string(),
            reason: format!(
                "not a parameter the sweep can vary; accepted: {}",
                PARAMS.iter().map(|p| p.field()).collect::<Vec<_>>().join(", ")
            ),
        })
    }

    /// The field's value in `file`.
    pub fn get(self, file: &CaseFile) -> f64 {
        match self {
            Param::DieFriction => file.contact.die_friction,
            Param::PistonFriction => file.contact.piston_friction,
        }
    }

    /// Sets the field in `file`.
    pub fn set(self, file: &mut CaseFile, value: f64) {
        match self {
            Param::DieFriction => file.contact.die_friction = value,
            Param::PistonFriction => file.contact.piston_friction = value,
        }
    }
}

/// `--values` as numbers: each must parse, none twice, at least one; the range is the case
/// schema's and is checked by [`variant`].
pub fn parse_values(param: Param, values: &[String]) -> Result<Vec<f64>, CaseError> {
    let bad =
        |reason: String| CaseError::Invalid { path: "--values".into(), field: param.field().into(), reason };
    if values.is_empty() {
        return Err(bad("no values given".into()));
    }
    let mut out: Vec<f64> = Vec::with_capacity(values.len());
    for s in values {
        let v: f64 = s.trim().parse().map_err(|_| bad(format!("`{s}` is not a number")))?;
        if out.contains(&v) {
            return Err(bad(format!("{v} is given twice")));
        }
        out.push(v);
    }
    Ok(out)
}

/// The case with `param` set to `value`, validated as a case file (an out-of-range value is
/// the schema's field-named error). Its origin names the variant; its name stays the case's.
pub fn variant(case: &Case, param: Param, value: f64) -> Result<Case, CaseError> {
    let mut file = case.file.clone();
    param.set(&mut file, value);
    let origin = format!("{} [{} = {value}]", case.origin, param.field());
    let text = toml::to_string(&file).map_err(|e| CaseError::Parse {
        path: origin.clone(),
        message: format!("serialising the variant: {e}"),
    })?;
    Case::parse(&text, &origin)
}
