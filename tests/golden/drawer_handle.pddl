; execplain: learned preconditions of grasp_handle on drawer_handle, one branch per qualitative mode.
; The action has no effects: execplain learns when it succeeds, not what it changes.
(define (domain execplain-grasp-handle)
  (:requirements :strips :negative-preconditions :disjunctive-preconditions)
  (:predicates (in-front-of-x) (in-front-of-y) (behind-x) (behind-y) (above) (below) (centered-x) (centered-y) (centered-z) (mode-default))
  (:action grasp-handle
    :parameters ()
    :precondition (and (mode-default) (not (in-front-of-x)) (not (in-front-of-y)) (not (behind-x)) (not (behind-y)) (centered-x) (centered-z))
    :effect (and))
)
