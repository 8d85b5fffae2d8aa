#pragma once
// The discrete axisymmetric hyperelastic solid as a parametrized nonlinear operator R(x; t) = 0.
//
// Formulation: total Lagrangian. For the mixed element the stationary point of
//     Pi(u, p) = int_V0 [ W_iso(F) + p J - G(p) ] dV0 - W_ext,   dV0 = 2 pi R dA
// is sought, where G is the complementary energy of the volumetric law (G(p) = p + p^2/(2K) for
// U = K/2 (J-1)^2, G = p when incompressible), so that p = U'(J) holds weakly
// (Simo & Taylor 1991; Bonet & Wood 2008, Ch. 8 "mixed formulations"). Displacement-only elements use
// W = W_iso + U(J).
//
// Unknowns x: the free equations. Every nodal displacement component and every pressure node owns a "dof";
// a dof is either free (mapped to an equation) or prescribed (value t * value at t = 1). Several dofs may map
// to one equation (rigid links). u_r = 0 is prescribed on nodes on the axis (R = 0).
#include "fem/kinematics.hpp"
#include "fem/load.hpp"
#include "fem/load_stepping.hpp"
#include "fem/model.hpp"
#include "fem/point_kernel.hpp"
#include "fem/thread_team.hpp"
#include "fem/wetted_volume.hpp"

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

namespace diaphragm::fem {

// Stress and strain measures at one point, Cauchy components in MPa.
struct PointStress {
  double srr = 0, szz = 0, stt = 0, srz = 0;
  double von_mises = 0, max_principal = 0;
  double J = 1, pressure = 0;  // pressure: the mixed field p (or U'(J)); hydrostatic Cauchy = p for J -> 1
};

class AxisymmetricSolid final : public ParametrizedOperator {
 public:
  explicit AxisymmetricSolid(Model model);

  // NonlinearOperator / ParametrizedOperator
  Eigen::Index size() const override { return n_eq_; }
  // Evaluation is const: it reads the parameter, load scales and contact multipliers set before it and
  // writes only its outputs, so several states may be evaluated at once.
  bool residual(const Vector& x, Vector& r) const override;
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override;
  bool linearize_scaled(const Vector& x, Vector& r, SparseMatrix& J, double& scale) const override;
  double residual_norm(const Vector& r) const override;
  double increment_norm(const Vector& dx) const override;
  double residual_scale(const Vector& x) const override;
  const std::vector<bool>* multiplier_equations() const override { return &is_pressure_eq_; }
  void set_parameter(double t) override { t_ = t; }
  bool parameter_derivative(const Vector& x, Vector& drdt) const override;
  // Total potential energy (solid_energy.cpp), N mm; nothing for a load without a potential or an inverted element.
  std::optional<double> potential_energy(const Vector& x) const override;
  // The energy stored in the rubber (strain energy, with the contact and self-contact penalties' share), N mm:
  // the potential energy less the loads' potentials. Nothing for an inverted element.
  std::optional<double> stored_energy(const Vector& x) const;
  bool augment(const Vector& x) override;
  void begin_step(const Vector& x) override;
  void accept_step() override;
  void reject_step() override;
  // Why x cannot be a result: the deformed surface passes through itself (boundary chords crossing deeper
  // than self_penetration_tolerance(); mesh/surface_crossings.hpp). Empty when it can.
  std::string state_defect(const Vector& x) const override;

  double parameter() const { return t_; }
  // Load histories: by default every load and prescribed value scales with t. A scale >= 0 holds the liquid
  // pressure, or the shaft's prescribed displacement / applied force, at that fraction of its value instead
  // (e.g. pressurise at a fixed shaft, then stroke the shaft at a fixed pressure); < 0 restores "follows t".
  void set_liquid_scale(double s) { liquid_scale_ = s; }
  // Threads for the element loop (thread_team.hpp); 0 = one per core (the default). Results are bitwise the same
  // for every count: every entry of r and K sums its element contributions in element order (assemble()).
  // Throws InputError (key "threads") for n < 0.
  void set_threads(int n);
  int threads() const { return team_->size(); }
  // CPU time of the assembly team's workers so far (s), beside the calling thread's (ThreadTeam).
  double worker_cpu_seconds() const { return team_->worker_cpu_seconds(); }
  void set_shaft_scale(double s) { shaft_scale_ = s; }
  // The natural state's share a in [0, 1] (Model::natural_state: the material sees F P0^a); < 0: follows t (the
  // installation step). Starts at 0: the mesh's shape is stress-free until the natural state is stepped on.
  void set_prestrain_scale(double s) { prestrain_scale_ = s; }
  double prestrain_factor() const {
    if (!model_.natural_state) return 0;
    return prestrain_scale_ >= 0 ? prestrain_scale_ : t_;
  }
  bool has_natural_state() const { return static_cast<bool>(model_.natural_state); }
  // The natural state's stretch P0^a at a reference point (identity without one), a = prestrain_factor().
  Mat3 natural_stretch(const Eigen::Vector2d& X) const;
  const Model& model() const { return model_; }
  const mesh::Mesh& mesh() const { return *model_.mesh; }
  int num_dofs() const { return static_cast<int>(eq_.size()); }
  // The equation of a dof (index as full_state), or -1 where it is prescribed.
  int equation(int dof) const { return eq_[static_cast<std::size_t>(dof)]; }
  // Number of free equations, displacement and pressure (the system size).
  Eigen::Index num_equations() const { return n_eq_; }
  // True for the equations of the pressure field (mixed element).
  const std::vector<bool>& pressure_equations() const { return is_pressure_eq_; }
  // Rigid link: make every `component` dof of the nodes on edges tagged `tag` share one equation.
  // Must be called before the first solve. Returns the equation index.
  int link_dofs(const std::string& tag, int component);

  // State access. full(x) holds every dof: displacements 2*node + component, then pressures.
  Vector full_state(const Vector& x) const;
  Eigen::Vector2d displacement(const Vector& x, int node) const;
  // Every mesh node's deformed (r, z), mm. The linear elements leave their mid-side (and centre) nodes
  // unused, held at zero: those are placed on the straight edges (the centre of the quadrilateral) their
  // corners span, which is where the element has them.
  std::vector<Eigen::Vector2d> deformed_nodes(const Vector& x) const;
  // Internal minus external force on each dof at x (zero on free dofs at equilibrium): on prescribed dofs,
  // the reaction the supports exert. Index as full_state.
  Vector dof_residual(const Vector& x) const;
  // Total reaction force (N) in `component` over the nodes of edges tagged `tag`.
  double reaction(const Vector& x, const std::string& tag, int component) const;
  std::vector<int> tag_nodes(const std::string& tag) const;  // sorted, unique

  // Rigid shaft (Model::shaft): its axial displacement (mm) and the axial force it exerts on the diaphragm
  // (N; in displacement control the reaction, in force control the applied force at equilibrium).
  bool has_shaft() const { return shaft_dof_ >= 0; }
  double shaft_displacement(const Vector& x) const;
  double shaft_force(const Vector& x) const;
  const std::vector<int>& shaft_nodes() const { return shaft_nodes_; }

  // Liquid volume bounded by the wetted surface (Model::liquid) relative to the reference, mm^3.
  double liquid_volume_change(const Vector& x) const;
  const WettedVolume* wetted_volume() const { return wetted_.get(); }

  // Contact (Model::contacts).
  struct ContactState {
    double max_penetration = 0;  // mm, >= 0
    int active_nodes = 0;
    double force_r = 0, force_z = 0;   // total contact force on the rubber, N (force_r sums ring forces)
    std::vector<double> part_force_z;  // per contact pair: axial force on the rubber, N
    std::vector<double> part_length;   // per contact pair: reference length of edges in contact, mm
  };
  ContactState contact_state(const Vector& x) const;
  double contact_penalty() const { return eps_; }
  double gap_tolerance() const { return gap_tol_; }
  // Self-contact (Model::contact.self): its state at x, penalty (MPa/mm) and penetration tolerance (mm).
  bool has_self_contact() const { return self_ != nullptr; }
  SelfContactState self_contact_state(const Vector& x) const;
  // The force the self-contact exerts on each dof at x (ring forces, N; index as full_state).
  Vector self_contact_force(const Vector& x) const;
  double self_contact_penalty() const { return self_eps_; }
  double self_gap_tolerance() const { return self_gap_tol_; }
  // A crossing of the boundary's chords deeper than this is a surface passing through itself, not a
  // contact's tolerated overlap: 5% of the mean boundary edge length (5 x the contact's default tolerance), mm.
  double self_penetration_tolerance() const { return penetration_tol_; }
  // Per mesh boundary edge: a free surface (not held by a prescribed displacement, bonded to the shaft or on
  // the axis), where the section may fold and crease.
  const std::vector<char>& free_surface_edges() const { return surface_edges_; }
  // Symbolic analyses the self-contact's changing pattern asked for (pattern rebuilds), for the cost report.
  int pattern_changes() const;

  // Stresses at every quadrature point (element-major) and recovered to nodes (average of the values
  // evaluated at the node in each element that shares it).
  std::vector<PointStress> quadrature_stresses(const Vector& x) const;
  std::vector<PointStress> nodal_stresses(const Vector& x) const;
  // Reference position of each quadrature point (element-major), for locating stress maxima.
  std::vector<Eigen::Vector2d> quadrature_points() const;
  // The displacement interpolated at each quadrature point (element-major), mm.
  std::vector<Eigen::Vector2d> quadrature_displacements(const Vector& x) const;
  int points_per_element() const { return nq_; }
  // The mesh's element family and the element's name ("p2p1", "q2q1", ...: to_string(ElementType) on
  // triangles, its tensor-product counterpart on quadrilaterals).
  mesh::CellShape cell_shape() const { return cell_; }
  std::string element_name() const;
  // Smallest J over all quadrature points.
  double min_jacobian(const Vector& x) const;

 private:
  void build_dofs();
  void build_geometry();
  void build_pattern();
  void build_gathers();
  // Assemble into the full-dof residual (and the equation Jacobian when K != nullptr). When dgdt is given,
  // also accumulate K_{eq,dof} * dgdt(dof) over prescribed dofs into kd. Returns the residual scale
  // (the norm of external loads and support reactions, N), or nothing if some J <= 0.
  std::optional<double> assemble(const Vector& x, Vector& r_full, SparseMatrix* K, const Vector* dgdt,
                                 Vector* kd) const;
  // The element of this mesh's family: P2/P1, P2, P1 on triangles; Q2/Q1, Q2, Q1 on quadrilaterals.
  ElementLayout element_layout() const {
    const bool quad = cell_ == mesh::CellShape::quadrilateral, linear = model_.element == ElementType::DisplacementP1;
    return {quad ? (linear ? 4 : 9) : (linear ? 3 : 6), model_.element == ElementType::TaylorHoodP2P1, quad ? 4 : 3};
  }
  // The nodes of element e (triangles or quadrilaterals, as the mesh has), in the mesh's node order.
  const int* element_nodes(int e) const {
    return cell_ == mesh::CellShape::quadrilateral ? mesh().quads[e].data() : mesh().triangles[e].data();
  }
  // Every load's share (Model::loads, the liquid's and the shaft actuator's; solid_loads.cpp) at its history's
  // factor into r_full (and the load stiffness into K / kd); ext2 += |f_ext|^2. per_unit_t: d f_ext / dt instead.
  void add_loads(const Vector& u, bool per_unit_t, Vector& r_full, SparseMatrix* K, const Vector* dgdt, Vector* kd,
                 double& ext2) const;
  LoadSite load_site() const;
  double load_factor(LoadHistory h, bool per_unit_t = false) const;
  double liquid_factor() const { return liquid_scale_ >= 0 ? liquid_scale_ : t_; }
  double shaft_factor() const { return shaft_scale_ >= 0 ? shaft_scale_ : t_; }
  double factor_of(int dof) const { return is_shaft_dof_[dof] ? shaft_factor() : t_; }
  void gather(const Vector& r_full, Vector& r) const;
  int element_dofs(int e, int* dofs) const;  // local -> full dof, returns count
  PointStress stress_at(const Mat3& F, double p) const;
  void build_contact();
  // Contact pressure from the augmented gap s = lambda - eps g (MPa), smoothed near 0; ds = d/ds.
  double contact_pressure(double s, double& ds) const;
  // Contact contributions at state u (full dofs) into r_full / K / kd.
  void add_contact(const Vector& u, Vector& r_full, SparseMatrix* K, const Vector* dgdt, Vector* kd) const;
  // Self-contact (solid_self_contact.cpp): the participating edges and the geometry, the deformed node
  // positions of a full state, the pairs at it (chatter control updated when `linearizing`), their
  // contributions and energy.
  void build_self_contact();
  std::vector<Eigen::Vector2d> positions(const Vector& u) const;
  bool passes_through_itself(const std::vector<Eigen::Vector2d>& x) const;
  std::vector<SelfContactGeometry::Pair> self_pairs(const std::vector<Eigen::Vector2d>& x, bool linearizing) const;
  void add_self_contact(const std::vector<Eigen::Vector2d>& x, const std::vector<SelfContactGeometry::Pair>& pairs,
                        Vector& r_full, SparseMatrix* K, const Vector* dgdt, Vector* kd) const;
  double self_contact_energy(const Vector& u) const;
  double self_multiplier(const SelfContactGeometry::Pair& p) const;
  // The sparsity pattern of the tangent: the elements' (pattern_) joined by the couplings of the self-contact
  // pairs in use. One per set of coupled edge pairs; rebuilt only when the set changes.
  struct SelfPattern {
    std::vector<std::pair<int, int>> edge_pairs;  // (slave, master) mesh edges, sorted
    SparseMatrix pattern;
    std::vector<int> base_to_full;  // value index in pattern_ -> value index in pattern
  };
  std::shared_ptr<const SelfPattern> self_pattern(const std::vector<SelfContactGeometry::Pair>& pairs) const;
  // Scatter a local vector/matrix over full dofs `dofs` (-1 entries skipped).
  void scatter(const int* dofs, int n, const double* re, const double* ke, Vector& r_full, SparseMatrix* K,
               const Vector* dgdt, Vector* kd) const;

  Model model_;
  mesh::CellShape cell_ = mesh::CellShape::triangle;
  int n_el_ = 0;  // elements (all of the one kind the mesh has)
  int n_nodes_ = 0, n_pdofs_ = 0;
  std::vector<int> pdof_of_node_;  // node -> pressure slot or -1
  std::vector<int> eq_;            // dof -> equation or -1 (prescribed)
  Vector prescribed_;              // dof -> value at t = 1 (prescribed dofs)
  Eigen::Index n_eq_ = 0;
  std::vector<bool> is_pressure_eq_;
  int nq_ = 0;
  std::vector<QuadraturePoint> qp_;
  SparseMatrix pattern_;
  std::vector<std::vector<int>> elem_pos_;
  // Per entry of r (dof) and of K (stored value): the element-buffer slots that add into it, in element
  // order (CSR: index[start[i] .. start[i+1])).
  struct Gather {
    std::vector<int> start, index;
  };
  Gather dof_gather_, matrix_gather_;
  std::shared_ptr<ThreadTeam> team_;  // per element: value index of (i, j) in pattern_, -1 if not free
  double t_ = 0;
  double h_ = 1, mu_ = 1;                // element size and shear modulus for scaling the pressure block
  // The loads: the model's, then the liquid's and the shaft actuator's (built from Model::liquid and Model::shaft).
  std::vector<std::shared_ptr<const Load>> loads_;
  double liquid_scale_ = -1, shaft_scale_ = -1, prestrain_scale_ = 0;
  std::vector<bool> is_shaft_dof_;
  // Shaft
  int shaft_dof_ = -1;
  std::vector<int> shaft_nodes_;
  // Contact: one entry per (pair, node) with the node's reference area weight (mm^2)
  struct ContactNode {
    int pair, node;
    double weight;
  };
  std::vector<ContactNode> contact_nodes_;
  std::vector<double> lambda_, lambda_committed_;  // multipliers (MPa) per contact node
  double eps_ = 0, gap_tol_ = 0;                   // penalty (MPa/mm), gap tolerance (mm)
  // Self-contact: geometry, multipliers per slave point, penalty, tolerance, the gap within which pairs join
  // the pattern before they act, and the penetration gate's tolerance.
  std::unique_ptr<SelfContactGeometry> self_;
  std::vector<char> surface_edges_;  // per mesh edge: a free surface (not held, bonded or on the axis)
  std::vector<char> self_edges_;     // per mesh edge: self-contact acts on it
  std::vector<double> self_lambda_, self_lambda_committed_;  // per slave edge, at its two ends (linear field)
  double self_last_worst_ = -1;  // the deepest penetration at the last multiplier update of this step (-1: none)
  double self_eps_ = 0, self_gap_tol_ = 0, self_search_ = 0, penetration_tol_ = 0;
  // State that evaluations update (const methods, so behind a mutex): the pattern in use, and per slave
  // participating edge the masters it paired with at the last linearisation, how often they changed in this
  // load step and the masters it is frozen to (empty: none).
  mutable std::mutex self_mutex_;
  mutable std::shared_ptr<const SelfPattern> self_pattern_;
  mutable bool self_pattern_reset_ = false;
  mutable int pattern_changes_ = 0;
  mutable std::vector<std::vector<int>> last_masters_, frozen_;  // per participating edge
  mutable std::vector<int> flips_;
  mutable SelfContactGeometry::Segmentation cuts_;  // the pieces of the slave edges, held through a load step
  // The pairs approached from outside (SelfContactGeometry::find), now and at the start of the step.
  mutable SelfContactGeometry::PairSet allowed_, allowed_at_start_;
  mutable int frozen_now_ = 0;
  int frozen_last_step_ = 0;
  // Liquid
  std::unique_ptr<WettedVolume> wetted_;
  double V0_ = 0;
};

}  // namespace diaphragm::fem
