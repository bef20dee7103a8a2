; Reverse a tower of three.
(define (problem blocks-reverse-3)
  (:domain blocks-hand)
  (:objects a b c)
  (:init (clear a) (on a b) (on b c) (ontable c) (handempty))
  (:goal (and (on c b) (on b a))))
