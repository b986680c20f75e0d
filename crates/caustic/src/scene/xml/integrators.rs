//! `<integrator>` elements: the XML builder does not know the estimators (they sit above the
//! scene); it hands out the element's type and parameters as a format-neutral
//! [`PluginSpec`], which the job layer's registry (`crate::job::registry`) turns into
//! settings with each estimator's own parser.

use super::build::Builder;
use super::tree::{Kind, Value};
use crate::scene::params::{Origin, Param, ParamSet, ParamValue, PluginSpec};
use crate::scene::SceneError;

impl<'t> Builder<'t> {
    pub(super) fn integrator(&mut self, o: usize) -> Result<PluginSpec, SceneError> {
        let obj = &self.tree.objects[o];
        let mut params = ParamSet::new(format!("<{}>", obj.loc.element), Origin::Xml(obj.loc.clone()));
        let mut unnamed = 0;
        for p in &obj.props {
            p.used.set(true);
            if let Value::Object(child) = p.value {
                if self.tree.objects[child].kind == Kind::Integrator {
                    // Mitsuba names an unnamed child `_arg_N`, N counting the unnamed ones.
                    let name = p.name.clone().unwrap_or_else(|| {
                        unnamed += 1;
                        format!("_arg_{}", unnamed - 1)
                    });
                    let spec = self.integrator(child)?;
                    params.push_unique(Param::new(
                        name,
                        ParamValue::Plugin(Box::new(spec)),
                        Origin::Xml(p.loc.clone()),
                    ))?;
                    continue;
                }
            }
            let value = match &p.value {
                Value::Integer(i) => ParamValue::Int(*i),
                Value::Float(f) => ParamValue::Float(*f),
                Value::Boolean(b) => ParamValue::Bool(*b),
                Value::String(s) => ParamValue::Str(s.clone()),
                other => ParamValue::Unsupported(other.tag(self.tree)),
            };
            params.push_unique(Param::new(p.name.clone().unwrap_or_default(), value, Origin::Xml(p.loc.clone())))?;
        }
        Ok(PluginSpec { ty: obj.ty.clone(), params })
    }
}
