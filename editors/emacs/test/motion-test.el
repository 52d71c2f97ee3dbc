;;; motion-test.el --- Batch test: the motion commands' progress, cancel and errors -*- lexical-binding: t; -*-

;; emacs --batch -Q -l editors/emacs/dcml-mode.el -l editors/emacs/test/dcml-test-harness.el -l editors/emacs/test/motion-test.el
;; Environment: DCML_TEST_FILE (the differential drive, with its scenarios), DCML_TEST_OUT (JSON written here),
;; DCML_LSP_CMD (JSON list), DCML_TEST_TIMEOUT (seconds, default 60), and what to do:
;; DCML_TEST_PLAN_CANCEL (a plan that runs for minutes: C-g while `dcml-plan' waits, then `dcml-cancel' on one
;; that runs in the background), DCML_TEST_TYPO (a scenario the server refuses: `dcml-simulate' it),
;; DCML_TEST_TRACK (any value: `dcml-track' with the scenario of the server's Track lens).

;;; Code:

(dcml-test-require-eglot)

(defun dcml-test-planning-p ()
  "Non-nil once the planner reports its propagations (in the mode line)."
  (and dcml-mode-line-progress (string-match-p "propagations" dcml-mode-line-progress)))

(defun dcml-test-buffer-text (name)
  (let ((buffer (get-buffer name)))
    (and buffer (with-current-buffer buffer (buffer-string)))))

(condition-case err
    (let* ((timeout (string-to-number (or (getenv "DCML_TEST_TIMEOUT") "60")))
           (cmd (getenv "DCML_LSP_CMD"))
           (plan (getenv "DCML_TEST_PLAN_CANCEL"))
           (typo (getenv "DCML_TEST_TYPO"))
           (track (getenv "DCML_TEST_TRACK")))
      (when (and cmd (not (string= cmd "")))
        (setq dcml-lsp-command (append (json-read-from-string cmd) nil)))
      (find-file (getenv "DCML_TEST_FILE"))
      (apply #'eglot (eglot--guess-contact))
      (dcml-test-put 'managed (and (dcml-test-wait #'eglot-managed-p timeout) t))
      (goto-char (point-max))
      (when plan
        ;; C-g while the command waits: what the user's C-g does, once the planner is at work.
        (let* ((model-buffer (current-buffer))
               (timer nil))
          (setq timer (run-at-time
                       0.1 0.1
                       (lambda ()
                         (when (dcml-test-planning-p)
                           (cancel-timer timer)
                           (dcml-test-put 'mode_line (format-mode-line mode-line-format nil nil model-buffer))
                           (setq quit-flag t)))))
          (let* ((dcml-motion-wait t)
                 (buffer (dcml-plan plan)))
            (cancel-timer timer)
            (dcml-test-put 'quit_text (and buffer (with-current-buffer buffer (buffer-string))))
            (dcml-test-put 'running_after_quit (length dcml--running))
            (dcml-test-put 'progress_after_quit dcml-mode-line-progress)))
        ;; In the background, then M-x dcml-cancel.
        (with-current-buffer (get-buffer "*DCML Plan*")
          (let ((inhibit-read-only t)) (erase-buffer)))
        (let ((dcml-motion-wait nil))
          (dcml-test-put 'background_returned (and (dcml--run-p (dcml-plan plan)) t))
          (dcml-test-put 'running_in_background (length dcml--running))
          (dcml-test-put 'planning (and (dcml-test-wait #'dcml-test-planning-p timeout) t))
          (dcml-test-put 'cancelled (dcml-cancel))
          (dcml-test-wait (lambda () (and (null dcml--running)
                                          (not (equal (dcml-test-buffer-text "*DCML Plan*") ""))))
                          timeout)
          (dcml-test-put 'cancel_text (dcml-test-buffer-text "*DCML Plan*"))
          (dcml-test-put 'progress_after_cancel dcml-mode-line-progress)))
      (when typo
        (dcml-test-put 'typo_error
                       (condition-case e
                           (progn (dcml-simulate typo) "no error")
                         (user-error (error-message-string e))
                         (error (format "not a user-error: %S" e))))
        (dcml-test-put 'running_after_error (length dcml--running))
        ;; A waited-for request (not a motion one) that fails: the same one line.
        (dcml-test-put 'preview_error
                       (condition-case e
                           (progn (dcml-preview "no-such-target") "no error")
                         (user-error (error-message-string e))
                         (error (format "not a user-error: %S" e)))))
      (when track
        (let* ((dcml-motion-wait t)
               (buffer (dcml-track)))
          (dcml-test-put 'track_text (and buffer (with-current-buffer buffer (buffer-string))))
          (dcml-test-put 'track_key (symbol-name (lookup-key dcml-mode-map (kbd "C-c C-t"))))
          (dcml-test-put 'running_after_track (length dcml--running))))
      (dcml-test-finish 0))
  (error
   (dcml-test-put 'lisp_error (error-message-string err))
   (dcml-test-finish 3)))

;;; motion-test.el ends here
