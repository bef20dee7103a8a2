(define (domain parameter)
  (:requirements :typing)
  (:types room)
  (:predicates (at ?r - room))
  (:action go
    :parameters (?from - room to - room)
    :precondition (at ?from)
    :effect (at ?to)))
