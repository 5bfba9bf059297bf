"""Hinge kinematics shared by the classifier (:mod:`freecad_origami.core.analysis`) and the
folding simulator (:mod:`freecad_origami.core.folding`): the compatibility matrix and the
first-order step (:mod:`.hinge`), the second-order forms and branches (:mod:`.second_order`,
the forms kept factored over the closure rows in :mod:`.closure_forms`)
and the work limits (:mod:`.budget`). Nothing here imports the classifier or the simulator."""
from .budget import AnalysisGaveUp, Budget
from .closure_forms import ClosureForms
from .hinge import (DENSE_MAX, FirstOrder, auto_rank_tol, compatibility_matrix,
                    data_precision, fans_by_degree, first_order,
                    hinge_rates_to_vertex_velocities, locally_flat_vertices,
                    modes_and_stresses, second_order_tol, sparse_small_singular,
                    surface_precision)
from .second_order import (FORMS_MAX, Branch, BranchSearch, cone_branches_local,
                           degenerate_hole_rows, flat_branches, hole_second_order_forms,
                           projected_stress_forms, quadratic_cone_branches,
                           second_order_forms, singular_branches, vertex_second_order_forms)

__all__ = ["AnalysisGaveUp", "Budget", "ClosureForms", "DENSE_MAX", "FirstOrder", "auto_rank_tol",
           "compatibility_matrix", "data_precision", "fans_by_degree", "first_order",
           "hinge_rates_to_vertex_velocities",
           "locally_flat_vertices", "modes_and_stresses", "second_order_tol",
           "sparse_small_singular", "surface_precision", "FORMS_MAX", "Branch",
           "BranchSearch", "cone_branches_local", "degenerate_hole_rows", "flat_branches",
           "hole_second_order_forms", "projected_stress_forms", "quadratic_cone_branches",
           "second_order_forms",
           "singular_branches", "vertex_second_order_forms"]
