"""Running the whole stack: its configuration, bring-up, the headless demo and the runtime benchmark."""
