; execplain: learned preconditions of pull on cup, one branch per qualitative mode.
; The action has no effects: execplain learns when it succeeds, not what it changes.
(define (domain execplain-pull)
  (:requirements :strips :negative-preconditions :disjunctive-preconditions)
  (:predicates (in-front-of-x) (in-front-of-y) (behind-x) (behind-y) (above) (below) (centered-x) (centered-y) (centered-z) (duration-short) (duration-long) (mode-short) (mode-long))
  (:action pull
    :parameters ()
    :precondition (or (and (mode-short) (not (in-front-of-x)) (not (in-front-of-y)) (not (behind-y)) (not (above)) (not (below)) (centered-y) (centered-z) (duration-short)) (and (mode-long) (not (in-front-of-x)) (not (in-front-of-y)) (behind-x) (not (behind-y)) (not (above)) (not (below)) (not (centered-x)) (centered-y) (centered-z) (duration-long)))
    :effect (and))
)
