"""Force models compared for speed against accuracy (``granflow compare``): each model x
integrator x dt x dtype on a two-disc collision, an elastic gas and a short hopper, each
timed and measured against the model's own converged run and, where a plugin knows one,
the closed form; the table, its Pareto fronts and their figure.

``models`` resolves a model (a plugin's named model or a TOML file), ``cases`` measures,
``plan`` lays out what runs, ``results`` turns results into rows, ``front`` finds the
Pareto front, ``report`` writes the outputs, ``run`` drives it on Dask. Importing this
package imports neither Dask nor pyarrow.
"""

from .closed_form import ClosedForm
from .front import pareto_front
from .models import Model, resolve

__all__ = ["ClosedForm", "Model", "pareto_front", "resolve"]
