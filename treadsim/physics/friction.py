"""The friction of a sliding block: one function that every structure and method uses.

The tangential force on the block along +x (the substrate's direction), or its stress, is the
asperities' shear plus the film's drag (docs/sliding.md):

    F_x = mu_c p_cont A_contact + D,   tau = mu_c p_cont + tau_film,

``mu_c`` the scene's ``friction.contact_coefficient``, ``D`` the film's drag on the substrate
(``physics.film.drag_stress`` integrated: the block's whole horizontal fluid force). A
disjoining film carries load but no asperity shear. Works on floats, numpy arrays and UFL.
"""

from __future__ import annotations


def friction(contact, drag, coefficient: float):
    """Tangential force (N) or stress (Pa) along +x: ``coefficient * contact + drag``, with
    ``contact`` the asperities' normal load (N) or pressure (Pa) and ``drag`` the film's."""
    return coefficient * contact + drag
