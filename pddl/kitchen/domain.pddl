; The kitchen domain of souschef: a two-armed robot with three spots (the stove with a
; burner under the pot and one under the frying pan, the worktop called kitchen, and the
; sink). The first ten actions realise the ten cooking functions of a recipe; the last
; seven (hold, place, move-to, open-tap, close-tap, fetch-water, transfer) are the ones
; a planner fills in. A burner is named by the vessel on it, and the static fact
; (has-burner ?v) of a scene says which vessels have one (the pot and the frying pan).
; The robot never walks away from a lit burner or running water.
(define (domain kitchen)
  (:requirements :typing :negative-preconditions :equality)
  (:types
    ingredient vessel tool - object
    mixture - ingredient
    spot arm state - object
    level - state)
  (:constants
    water - ingredient
    frying-pan pot measuring-cup - vessel
    low middle high - level
    stove kitchen sink - spot
    arm1 arm2 - arm)
  (:predicates
    (at ?o - object ?s - spot)
    (in ?c - ingredient ?v - vessel)
    (robot-at ?s - spot)
    (holding ?a - arm ?o - object)
    (arm-free ?a - arm)
    (tap-open)
    (has-burner ?v - vessel)
    (stove-on ?v - vessel)
    (heat-level ?v - vessel ?l - level)
    (heated ?i - ingredient ?s - state)
    (cooked ?i - ingredient ?s - state)
    (boiled ?i - ingredient ?s - state)
    (stirred ?i - ingredient ?s - state ?t - tool)
    (stir-fried ?i - ingredient ?s - state ?t - tool)
    (mixed ?m - mixture ?i1 - ingredient ?i2 - ingredient ?t - tool))

  ; ---- the cooking functions ----

  ; The held ingredient (a bottle, a carton) goes into the vessel; the hand keeps it.
  (:action pour
    :parameters (?i - ingredient ?v - vessel ?a - arm ?s - spot)
    :precondition (and (holding ?a ?i) (robot-at ?s) (at ?v ?s))
    :effect (in ?i ?v))

  (:action mix
    :parameters (?m - mixture ?i1 ?i2 - ingredient ?v - vessel ?t - tool ?s - spot
                 ?a1 ?a2 - arm)
    :precondition (and (not (= ?i1 ?i2)) (in ?i1 ?v) (in ?i2 ?v) (at ?v ?s)
                       (robot-at ?s) (holding ?a1 ?t) (arm-free ?a2) (not (= ?a1 ?a2)))
    :effect (and (mixed ?m ?i1 ?i2 ?t) (in ?m ?v) (not (in ?i1 ?v)) (not (in ?i2 ?v))))

  ; A burner is lit only under a vessel that has one and stands on the stove, at the
  ; middle level.
  (:action turn-on-stove
    :parameters (?v - vessel ?a - arm)
    :precondition (and (robot-at stove) (arm-free ?a) (has-burner ?v) (not (stove-on ?v))
                       (at ?v stove))
    :effect (and (stove-on ?v) (heat-level ?v middle)))

  (:action set-stove
    :parameters (?from ?to - level ?v - vessel ?a - arm)
    :precondition (and (robot-at stove) (arm-free ?a) (stove-on ?v) (heat-level ?v ?from)
                       (not (= ?from ?to)))
    :effect (and (not (heat-level ?v ?from)) (heat-level ?v ?to)))

  (:action turn-off-stove
    :parameters (?l - level ?v - vessel ?a - arm)
    :precondition (and (robot-at stove) (arm-free ?a) (stove-on ?v) (heat-level ?v ?l))
    :effect (and (not (stove-on ?v)) (not (heat-level ?v ?l))))

  (:action stir
    :parameters (?i - ingredient ?t - tool ?v - vessel ?st - state ?s - spot ?a - arm)
    :precondition (and (in ?i ?v) (at ?v ?s) (robot-at ?s) (holding ?a ?t))
    :effect (stirred ?i ?st ?t))

  (:action heat
    :parameters (?i - ingredient ?v - vessel ?st - state)
    :precondition (and (in ?i ?v) (at ?v stove) (robot-at stove) (stove-on ?v))
    :effect (heated ?i ?st))

  (:action cook
    :parameters (?i - ingredient ?st - state)
    :precondition (and (in ?i frying-pan) (at frying-pan stove) (robot-at stove)
                       (stove-on frying-pan))
    :effect (cooked ?i ?st))

  (:action boil
    :parameters (?i - ingredient ?st - state)
    :precondition (and (in ?i pot) (at pot stove) (robot-at stove) (stove-on pot))
    :effect (boiled ?i ?st))

  ; One hand works the tool, the other steadies the vessel on the stove.
  (:action stir-fry
    :parameters (?i - ingredient ?v - vessel ?t - tool ?st - state ?s - spot ?a1 ?a2 - arm)
    :precondition (and (= ?s stove) (in ?i ?v) (at ?v ?s) (robot-at ?s) (holding ?a1 ?t)
                       (arm-free ?a2) (stove-on ?v))
    :effect (stir-fried ?i ?st ?t))

  ; ---- the actions a planner fills in ----

  (:action hold
    :parameters (?o - object ?a - arm ?s - spot)
    :precondition (and (at ?o ?s) (robot-at ?s) (arm-free ?a))
    :effect (and (holding ?a ?o) (not (arm-free ?a)) (not (at ?o ?s))))

  (:action place
    :parameters (?o - object ?a - arm ?s - spot)
    :precondition (and (holding ?a ?o) (robot-at ?s))
    :effect (and (not (holding ?a ?o)) (arm-free ?a) (at ?o ?s)))

  (:action move-to
    :parameters (?from ?to - spot)
    :precondition (and (robot-at ?from) (not (= ?from ?to)) (not (tap-open))
                       (not (stove-on pot)) (not (stove-on frying-pan)))
    :effect (and (not (robot-at ?from)) (robot-at ?to)))

  (:action open-tap
    :parameters (?a - arm)
    :precondition (and (robot-at sink) (arm-free ?a) (not (tap-open)))
    :effect (tap-open))

  (:action close-tap
    :parameters (?a - arm)
    :precondition (and (robot-at sink) (arm-free ?a) (tap-open))
    :effect (not (tap-open)))

  (:action fetch-water
    :parameters (?a - arm)
    :precondition (and (robot-at sink) (holding ?a measuring-cup) (tap-open))
    :effect (in water measuring-cup))

  ; Pours the content of a held vessel into another vessel at the same spot.
  (:action transfer
    :parameters (?i - ingredient ?from ?to - vessel ?a - arm ?s - spot)
    :precondition (and (holding ?a ?from) (in ?i ?from) (robot-at ?s) (at ?to ?s))
    :effect (and (in ?i ?to) (not (in ?i ?from)))))
