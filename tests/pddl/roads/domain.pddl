; A truck drives over roads of different lengths; loading costs 1.
(define (domain roads)
  (:requirements :typing :action-costs)
  (:types place package)
  (:predicates (truck-at ?p - place) (at ?x - package ?p - place) (in ?x - package)
               (road ?a ?b - place))
  (:functions (total-cost) - number (road-length ?a ?b - place) - number)
  (:action drive
    :parameters (?a ?b - place)
    :precondition (and (truck-at ?a) (road ?a ?b))
    :effect (and (truck-at ?b) (not (truck-at ?a))
                 (increase (total-cost) (road-length ?a ?b))))
  (:action load
    :parameters (?x - package ?p - place)
    :precondition (and (truck-at ?p) (at ?x ?p))
    :effect (and (in ?x) (not (at ?x ?p)) (increase (total-cost) 1)))
  (:action unload
    :parameters (?x - package ?p - place)
    :precondition (and (truck-at ?p) (in ?x))
    :effect (and (at ?x ?p) (not (in ?x)) (increase (total-cost) 1))))
