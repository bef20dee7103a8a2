(define (domain fuel)
  (:requirements :strips)
  (:functions (fuel) - number)
  (:predicates (at ?x))
  (:action fly
    :parameters (?a ?b)
    :precondition (and (at ?a) (>= (fuel) 1))
    :effect (and (at ?b) (not (at ?a)))))
