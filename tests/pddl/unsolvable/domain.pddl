; One-way doors and a key that breaks when used.
(define (domain one-way)
  (:requirements :strips :typing)
  (:types room key)
  (:predicates (at ?r - room) (door ?a ?b - room) (locked ?a ?b - room)
               (has ?k - key) (key-at ?k - key ?r - room) (fits ?k - key ?a ?b - room))
  (:action walk
    :parameters (?a ?b - room)
    :precondition (and (at ?a) (door ?a ?b))
    :effect (and (at ?b) (not (at ?a))))
  (:action take
    :parameters (?k - key ?r - room)
    :precondition (and (at ?r) (key-at ?k ?r))
    :effect (and (has ?k) (not (key-at ?k ?r))))
  (:action unlock
    :parameters (?k - key ?a ?b - room)
    :precondition (and (at ?a) (has ?k) (locked ?a ?b) (fits ?k ?a ?b))
    :effect (and (door ?a ?b) (not (locked ?a ?b)) (not (has ?k)))))
