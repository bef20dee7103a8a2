; Switches that toggle lamps; a lamp may only be lit when its neighbour is dark.
(define (domain lights)
  (:requirements :strips :negative-preconditions :equality)
  (:predicates (lit ?l) (lamp ?l) (next ?a ?b))
  (:action light
    :parameters (?l ?n)
    :precondition (and (lamp ?l) (not (lit ?l)) (next ?l ?n) (not (lit ?n)))
    :effect (lit ?l))
  (:action darken
    :parameters (?l)
    :precondition (and (lamp ?l) (lit ?l))
    :effect (not (lit ?l)))
  (:action swap
    :parameters (?a ?b)
    :precondition (and (next ?a ?b) (not (= ?a ?b)) (lit ?a) (not (lit ?b)))
    :effect (and (lit ?b) (not (lit ?a)))))
