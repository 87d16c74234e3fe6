//! Isotropic linear elastic materials of the cupula models (REFERENCE section 7; Santos
//! 2019, thesis Contributions IV-V).

/// An isotropic linear elastic solid. `Copy`; [`Default`] is [`Material::cupula`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus `E`, Pa.
    pub youngs_pa: f64,
    /// Poisson's ratio `nu`, dimensionless, in (-1, 0.5).
    pub poisson: f64,
    /// Density `rho`, kg/m^3.
    pub density_kg_m3: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material::cupula()
    }
}

impl Material {
    /// Cupula gel: E = 5e-6 MPa = 5 Pa, nu = 0.49, rho = 1e-9 ton/mm^3 = 1000 kg/m^3
    /// (Santos 2019, Contributions IV-V; E close to the 5.4 Pa of Selva, Oman & Stone
    /// 2009, J. Vestib. Res.).
    pub fn cupula() -> Self {
        Material {
            youngs_pa: 5.0,
            poisson: 0.49,
            density_kg_m3: 1000.0,
        }
    }

    /// Otoconia (calcium carbonate crystals): E = 6.6 MPa, nu = 0.45, rho = 2.4e-9
    /// ton/mm^3 = 2400 kg/m^3 (Santos 2019, Contribution V).
    pub fn otoconia() -> Self {
        Material {
            youngs_pa: 6.6e6,
            poisson: 0.45,
            density_kg_m3: 2400.0,
        }
    }

    /// Endolymph as a very soft solid: E = 1.27e-7 MPa = 0.127 Pa (shear modulus ~
    /// viscosity / T with T = 1/50 s), nu = 0.49, rho = 1000 kg/m^3 (Santos 2019,
    /// Contribution IV).
    pub fn endolymph_soft_solid() -> Self {
        Material {
            youngs_pa: 0.127,
            poisson: 0.49,
            density_kg_m3: 1000.0,
        }
    }

    /// Shear modulus `mu = E / (2 (1 + nu))`, Pa.
    pub(crate) fn shear_modulus_pa(&self) -> f64 {
        self.youngs_pa / (2.0 * (1.0 + self.poisson))
    }

    /// Lame's first parameter `lambda = E nu / ((1 + nu)(1 - 2 nu))`, Pa (3D and plane
    /// strain).
    pub(crate) fn lame_lambda_pa(&self) -> f64 {
        self.youngs_pa * self.poisson / ((1.0 + self.poisson) * (1.0 - 2.0 * self.poisson))
    }

    /// Whether the parameters are physical: `E > 0`, `-1 < nu < 0.5`, `rho > 0`, finite.
    pub(crate) fn is_valid(&self) -> bool {
        self.youngs_pa.is_finite()
            && self.youngs_pa > 0.0
            && self.poisson > -1.0
            && self.poisson < 0.5
            && self.density_kg_m3.is_finite()
            && self.density_kg_m3 > 0.0
    }
}
