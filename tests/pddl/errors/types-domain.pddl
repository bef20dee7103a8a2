(define (domain mistakes)
  (:requirements :typing)
  (:types room ball - thing)
  (:constants kitchen - room)
  (:predicates (at ?b - ball ?r - room) (holding ?b - ball) (lamp ?l - lamp))
  (:action carry
    :parameters (?b - ball ?r - room)
    :precondition (and (at ?b ?r) (at ?r ?b) (holding ?b ?r))
    :effect (and (at ?b kitchen) (not (at ?b cellar)) (holds ?b) (holding ?x))))
