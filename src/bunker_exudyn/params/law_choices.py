"""The laws a vehicle file chooses between: the allowed values of each string option of
:mod:`bunker_exudyn.params.vehicle` (the authors' model first, then the physical profile's where there
is one; docs/modelling.md says what each does).
"""
from __future__ import annotations

#: Damping laws of the belt bushings (Belt.bushing_damping): the authors' viscous D = ratio x K,
#: the viscous equivalent of a loss factor at one frequency, or rate-independent hysteresis
#: (:func:`bunker_exudyn.physics.belt.hysteresis_stiffness`).
BUSHING_DAMPING_MODELS = ("authors", "loss_factor", "hysteretic")
#: How a bushing's elastic law acts (Belt.bushing_kinematics): "connector", Exudyn's
#: RigidBodySpringDamper (f = K u in the first element's frame, torque K a on the Tait-Bryan
#: angles: not the gradient of 1/2 K u^2, so its forces do work the stored energy does not
#: hold), or "potential", the generalized forces of that stored energy (the moment u x f on the
#: first element and the torque G(a)^-T K a; model.belt_interactions.bushing_forces).
BUSHING_KINEMATICS = ("connector", "potential")
#: The belt's geometry where it wraps a wheel: "polygon" (the rigid elements' flat faces and
#: hinge chords, the authors' model) or "continuous" (the continuous belt the elements stand for:
#: on the wheels it wraps the inner surface is the wheel's circle, and every hinge chord is as long
#: as the arc between the hinges; physics.belt.wrapped_surface, physics.belt.chord_shortening).
WRAP_GEOMETRIES = ("polygon", "continuous")
#: Roller-belt contact laws (RollerContact.contact_model): the authors' point law under the wheel
#: centre with the tanh window, or the wheel's cylinder against each element's flat face
#: (:mod:`bunker_exudyn.physics.cylinder_contact`).
ROLLER_CONTACT_MODELS = ("authors", "cylinder")
#: How the sprocket grips the belt (RollerContact.sprocket_drive): the authors' viscous no-slip law
#: on the inner face; friction in proportion to the normal force at the belt's pitch line, rising
#: with the slip speed (tanh over ``sprocket_friction_slip_m_per_s``: viscous below it); or the
#: same friction as an elastic-plastic stick (the rubber's shear stiffness up to mu N, sliding
#: beyond: physics.roller_contact.stick_friction_force; needs the cylinder contact).
SPROCKET_DRIVES = ("authors", "pitch_friction", "pitch_stick")
#: Where the authors' point law applies its force on the element (RollerContact.force_point): at
#: the anchor the contact manager sets where the wheel centre was at the start of each step (the
#: pair connector's marker: a contact point that lags the wheel within a step), or under the
#: wheel centre as it is (the authors' code: the torque d_x x F of the current offset d_x;
#: docs/authors_model.md §5).
ROLLER_FORCE_POINTS = ("step_anchor", "wheel_centre")
#: Direction of the belt-terrain normal force (GroundContact.normal_direction): along the element's
#: normal with the sinkage measured vertically (the authors' code: no potential on a tilted
#: element), or the penetration and the force both along the surface's normal (a potential of the
#: element's position; physics.element_contact).
NORMAL_DIRECTIONS = ("element", "surface")
#: Grouser traction (GroundContact.grouser_traction): passive earth and surcharge on every sunk
#: grouser face on top of the shear under the belt (the authors' model), or the soil sheared on the
#: plane through the grouser tips plus on the two side planes of the soil held between the grousers
#: (Bekker 1956; Wong 2008 Sec. 2.4), bounded by the Mohr-Coulomb capacity of those areas.
GROUSER_TRACTIONS = ("faces", "tip_plane")
#: Direction of the soil's shear stress (GroundContact.shear_direction): the slip velocity, scaled
#: down below the regularisation speed (the authors' code: viscous at low slip), or the elastic
#: shear displacement, an elastic-plastic soil with Janosi hardening and stiff unloading.
SHEAR_DIRECTIONS = ("slip_velocity", "displacement")
#: How the face forces (bulldozing, grouser) come on with the soil sinkage (GroundContact.face_onset):
#: a step at the 1 mm rule (the authors' model) or a smooth ramp over the same millimetre.
FACE_ONSETS = ("step", "ramp")
#: How the rubber under a belt-ground contact point compresses (GroundContact.rubber_compression):
#: "unconfined", k_r = E / t (the authors' model: the uniaxial modulus of a free rubber column), or
#: "bonded_block", the compression modulus of a rubber block held at both loaded faces (Gent and
#: Lindley 1959: E (1 + beta S^2) with the block's shape factor S, in series with the bulk
#: modulus; physics.belt.bonded_block_modulus).
RUBBER_COMPRESSIONS = ("unconfined", "bonded_block")
#: Drive sources of the sprockets (Drive.source).
DRIVE_SOURCES = ("speed", "motor")
