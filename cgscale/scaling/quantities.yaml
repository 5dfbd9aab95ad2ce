# Named physical quantities of the scaling engine.
#
# Each entry gives the quantity's SI unit, from which its dimension over length,
# density and time is derived (mass = density x length^3; nothing is tabulated by
# hand). Optional keys:
#   is:     the more general quantity it is a kind of; a rule's override for the
#           parent applies to it unless the rule overrides it by name.
#   plane:  true for quantities that are "per unit thickness" in the 2D (plane)
#           convention of the paper (Eq. 35): force, mass, energy, stiffness ...
#           With --plane their dimension loses one power of length.
#   doc:    one line for `cgscale scale` and the README.
length:                  {unit: m, doc: any length (radii, domain, displacements)}
time:                    {unit: s, doc: any duration}
density:                 {unit: kg/m^3, doc: mass density of the particle material}
mass:                    {unit: kg, plane: true, doc: particle mass}
mass_flow_rate:          {unit: kg/s, plane: true, doc: mass passing a section per unit time (a silo's discharge rate)}
velocity:                {unit: m/s, doc: translational velocity}
angular_velocity:        {unit: 1/s, doc: rotational velocity}
acceleration:            {unit: m/s^2, doc: translational acceleration}
gravity:                 {unit: m/s^2, is: acceleration, doc: gravitational acceleration g}
force:                   {unit: N, plane: true, doc: any force (Table 1)}
contact_force:           {unit: N, is: force, plane: true, doc: particle-particle or particle-wall contact force}
body_force:              {unit: N, is: force, plane: true, doc: body force such as the weight m g}
fluid_force:             {unit: N, is: force, plane: true, doc: drag or pressure-gradient force from a fluid}
cohesive_force:          {unit: N, is: force, plane: true, doc: adhesive or liquid-bridge force}
van_der_waals_force:     {unit: N, is: cohesive_force, plane: true, doc: long-range van der Waals force}
torque:                  {unit: N*m, plane: true, doc: moment of a force}
moment_of_inertia:       {unit: kg*m^2, plane: true, doc: rotational inertia of a particle}
stress:                  {unit: Pa, doc: any stress (Table 1)}
pressure:                {unit: Pa, is: stress, doc: isotropic stress, fluid pressure}
confining_stress:        {unit: Pa, is: stress, doc: lateral stress applied by the servo walls}
youngs_modulus:          {unit: Pa, is: stress, doc: Young's modulus E of the particle material}
shear_modulus:           {unit: Pa, is: stress, doc: shear modulus G}
elastic_constant:        {unit: Pa, is: stress, doc: "Poeschel's elastic constant B = 2E/(3(1-nu^2)) (Eq. 19)"}
dissipative_constant:    {unit: s, doc: "Poeschel's dissipative material constant A (Eq. 20)"}
strain:                  {unit: "1", doc: strain (Table 1)}
strain_rate:             {unit: 1/s, doc: loading strain rate}
poisson_ratio:           {unit: "1", doc: Poisson's ratio nu}
restitution:             {unit: "1", doc: coefficient of restitution}
friction:                {unit: "1", doc: Coulomb friction coefficient}
porosity:                {unit: "1", doc: void fraction of the sample}
angle:                   {unit: "1", doc: "an angle (degrees or radians: no dimension), e.g. a sample's friction angle"}
stiffness:               {unit: N/m, plane: true, doc: contact spring constant given as such}
normal_stiffness:        {unit: N/m, is: stiffness, plane: true, doc: normal contact spring constant k_n}
tangential_stiffness:    {unit: N/m, is: stiffness, plane: true, doc: "tangential spring constant kappa_t (Bierwisch Pi_3)"}
damping_coefficient:     {unit: N*s/m, plane: true, doc: viscous damping coefficient of a contact (force per velocity)}
damping_parameter:       {unit: Pa*s, doc: "empirical damping parameter gamma_n of Bierwisch et al. (Pi_2 = gamma_n / (R sqrt(rho E)))"}
energy:                  {unit: J, plane: true, doc: any energy}
kinetic_energy:          {unit: J, is: energy, plane: true, doc: kinetic energy of the particles}
kinetic_energy_density:  {unit: J/m^3, doc: kinetic energy per unit volume (Table 1)}
strain_energy_density:   {unit: J/m^3, doc: strain energy per unit volume (Table 1)}
surface_energy_density:  {unit: J/m^2, doc: "surface energy density w (Bierwisch Pi_1 = w / (R E))"}
power:                   {unit: W, plane: true, doc: energy per time}
time_step:               {unit: s, is: time, doc: integration time step}
